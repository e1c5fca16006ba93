#include "engine/farm.hpp"

#include <algorithm>
#include <stdexcept>

#include "model/ode_world.hpp"

namespace nw::engine {

// The state of one run() call; lives on the caller's stack until every task of it has finished.
struct Farm::Batch {
  std::vector<std::function<void()>> tasks;
  std::vector<std::exception_ptr> errors;
  std::size_t remaining = 0;  // guarded by Farm::mutex_
  std::condition_variable done_cv;
};

Farm::Farm(std::size_t threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  workers_.reserve(threads);
  for (std::size_t i = 0; i < threads; ++i) workers_.emplace_back([this] { worker_loop(); });
}

Farm::~Farm() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void Farm::worker_loop() {
  // ODE's per-thread setup, once per worker (run_episode repeats the call, which is cheap).
  model::ode_thread_init();
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    work_cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping and nothing left
    const Item item = queue_.front();
    queue_.pop_front();
    lock.unlock();
    std::exception_ptr error;
    try {
      item.batch->tasks[item.index]();
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    ++tasks_run_;
    if (error) item.batch->errors[item.index] = error;
    if (--item.batch->remaining == 0) item.batch->done_cv.notify_all();
  }
}

void Farm::run(std::vector<std::function<void()>> tasks) {
  if (tasks.empty()) return;
  Batch batch;
  batch.tasks = std::move(tasks);
  batch.errors.resize(batch.tasks.size());
  {
    std::unique_lock<std::mutex> lock(mutex_);
    batch.remaining = batch.tasks.size();
    for (std::size_t i = 0; i < batch.tasks.size(); ++i) queue_.push_back({&batch, i});
    work_cv_.notify_all();
    batch.done_cv.wait(lock, [&] { return batch.remaining == 0; });
  }
  for (const auto& e : batch.errors)
    if (e) std::rethrow_exception(e);
}

std::vector<EpisodeResult> Farm::run_episodes(const std::vector<EpisodeRequest>& batch) {
  std::vector<EpisodeResult> out(batch.size());
  std::vector<std::function<void()>> tasks;
  tasks.reserve(batch.size());
  for (std::size_t i = 0; i < batch.size(); ++i) {
    if (!batch[i].controller) throw std::invalid_argument("Farm::run_episodes: request without a controller");
    tasks.push_back([&out, &batch, i] {
      const EpisodeRequest& r = batch[i];
      out[i] = run_episode(r.robot ? *r.robot : model::coman(), *r.controller, r.setup, r.seed);
    });
  }
  run(std::move(tasks));
  return out;
}

std::size_t Farm::tasks_run() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tasks_run_;
}

}  // namespace nw::engine
