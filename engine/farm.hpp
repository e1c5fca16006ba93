// The farm: a pool of worker threads that evaluates batches of independent jobs (episodes or any
// closure) submitted by any number of concurrent callers (one per running optimization).
//
// A batch is a vector of tasks; run() blocks its caller until every task of the batch has run and
// returns the results in submission order. Tasks of all batches share one FIFO queue, so several
// optimizations keep the workers busy while each of them waits for its own batch.
//
// Determinism: a task must be a pure function of its inputs (an episode is: it builds its own ODE
// world and seeds the per-thread ODE generator from its own seed, engine/episode.hpp). Which worker
// runs a task, and what runs beside it, then cannot change its result; results are stored by index,
// never in completion order. tests/engine/test_farm.cpp checks an episode alone against the same
// episode inside a full farm, bit for bit.
//
// Do not call run() from inside a task: a worker waiting for its own farm can deadlock it.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "engine/episode.hpp"
#include "model/controller.hpp"
#include "model/robot_model.hpp"

namespace nw::engine {

// One episode to run: what run_episode takes. The controller is shared (immutable) by all requests
// that use it.
struct EpisodeRequest {
  const model::RobotModel* robot = nullptr;  // nullptr = model::coman()
  std::shared_ptr<const model::ControllerSpec> controller;
  EpisodeSetup setup;
  std::uint64_t seed = 0;
};

class Farm {
 public:
  // threads == 0: all hardware threads (std::thread::hardware_concurrency(), at least 1).
  explicit Farm(std::size_t threads = 0);
  ~Farm();
  Farm(const Farm&) = delete;
  Farm& operator=(const Farm&) = delete;

  std::size_t threads() const { return workers_.size(); }

  // Runs every task of the batch on the workers and blocks until all of them have finished. If
  // tasks threw, the exception of the lowest-index failing task is rethrown (after the whole
  // batch has finished, so no task outlives the call). Thread-safe: any number of threads may
  // call run() at once.
  void run(std::vector<std::function<void()>> tasks);

  // Evaluates closures and returns their results in submission order.
  template <class R>
  std::vector<R> map(const std::vector<std::function<R()>>& jobs) {
    std::vector<R> out(jobs.size());
    std::vector<std::function<void()>> tasks;
    tasks.reserve(jobs.size());
    for (std::size_t i = 0; i < jobs.size(); ++i)
      tasks.push_back([&out, &jobs, i] { out[i] = jobs[i](); });
    run(std::move(tasks));
    return out;
  }

  // Runs episodes; results in submission order.
  std::vector<EpisodeResult> run_episodes(const std::vector<EpisodeRequest>& batch);

  // Tasks run since construction (for benchmarks and tests).
  std::size_t tasks_run() const;

 private:
  struct Batch;
  struct Item {
    Batch* batch;
    std::size_t index;
  };
  void worker_loop();

  mutable std::mutex mutex_;
  std::condition_variable work_cv_;
  std::deque<Item> queue_;
  bool stopping_ = false;
  std::size_t tasks_run_ = 0;
  std::vector<std::thread> workers_;
};

}  // namespace nw::engine
