// The farm: results in submission order, concurrent callers, exceptions, and the determinism
// guarantee (an episode alone == the same episode inside a full farm, bit for bit).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "engine/controller_file.hpp"
#include "engine/farm.hpp"

using namespace nw;
using namespace nw::engine;

TEST(Farm, DefaultUsesAllHardwareThreads) {
  Farm farm;
  EXPECT_EQ(farm.threads(), std::max(1u, std::thread::hardware_concurrency()));
  Farm two(2);
  EXPECT_EQ(two.threads(), 2u);
}

TEST(Farm, ResultsInSubmissionOrder) {
  Farm farm(3);
  std::vector<std::function<int()>> jobs;
  for (int i = 0; i < 200; ++i)
    jobs.push_back([i] {
      if (i % 7 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
      return i * i;
    });
  const auto out = farm.map(jobs);
  ASSERT_EQ(out.size(), 200u);
  for (int i = 0; i < 200; ++i) EXPECT_EQ(out[i], i * i);
  EXPECT_EQ(farm.tasks_run(), 200u);
  farm.run({});  // an empty batch returns at once
}

TEST(Farm, ManyConcurrentCallers) {
  Farm farm(2);
  std::atomic<int> bad{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 6; ++c) {
    callers.emplace_back([&, c] {
      for (int round = 0; round < 20; ++round) {
        std::vector<std::function<long()>> jobs;
        for (int i = 0; i < 17; ++i) jobs.push_back([=] { return 1000L * c + 100L * round + i; });
        const auto out = farm.map(jobs);
        for (int i = 0; i < 17; ++i)
          if (out[i] != 1000L * c + 100L * round + i) ++bad;
      }
    });
  }
  for (auto& t : callers) t.join();
  EXPECT_EQ(bad.load(), 0);
  EXPECT_EQ(farm.tasks_run(), 6u * 20u * 17u);
}

TEST(Farm, RethrowsTheLowestIndexExceptionAfterTheWholeBatch) {
  Farm farm(2);
  std::atomic<int> ran{0};
  std::vector<std::function<void()>> tasks;
  for (int i = 0; i < 10; ++i)
    tasks.push_back([i, &ran] {
      ++ran;
      if (i == 3) throw std::runtime_error("task 3");
      if (i == 7) throw std::runtime_error("task 7");
    });
  try {
    farm.run(tasks);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "task 3");
  }
  EXPECT_EQ(ran.load(), 10);
  // the farm still works afterwards
  const auto out = farm.map(std::vector<std::function<int()>>{[] { return 5; }});
  EXPECT_EQ(out[0], 5);
}

// One episode run alone on this thread and the same episode inside a farm that is busy with other
// episodes (two callers at once): identical trajectory hashes and metrics.
TEST(Farm, EpisodeAloneEqualsEpisodeInsideAFullFarm) {
  ControllerConfig cfg = load_controller_config("stand");
  std::shared_ptr<const model::ControllerSpec> stand = make_controller(cfg);
  apply_params(cfg, {{"squat_amplitude", 0.2}, {"motion_frequency", 1.5}}, "test");
  std::shared_ptr<const model::ControllerSpec> squat = make_controller(cfg);
  EpisodeSetup setup;
  setup.duration_s = 0.4;
  setup.robot.torque_noise = true;

  const EpisodeResult alone = run_episode(model::coman(), *squat, setup, 42);
  ASSERT_EQ(alone.status, EpisodeStatus::Ok) << alone.message;

  Farm farm(2);
  std::vector<EpisodeRequest> batch;
  for (int i = 0; i < 6; ++i) {
    batch.push_back({nullptr, i % 2 ? stand : squat, setup, static_cast<std::uint64_t>(100 + i)});
    if (i == 2 || i == 5) batch.push_back({nullptr, squat, setup, 42});
  }
  std::vector<EpisodeResult> other;
  std::thread second([&] {
    std::vector<EpisodeRequest> b2;
    for (int i = 0; i < 4; ++i) b2.push_back({nullptr, stand, setup, static_cast<std::uint64_t>(7 + i)});
    other = farm.run_episodes(b2);
  });
  const auto res = farm.run_episodes(batch);
  second.join();
  ASSERT_EQ(res.size(), 8u);
  for (std::size_t i : {3u, 7u}) {
    EXPECT_EQ(res[i].trajectory_hash, alone.trajectory_hash) << "request " << i;
    EXPECT_EQ(res[i].steps, alone.steps);
    EXPECT_EQ(res[i].distance_m, alone.distance_m);
    EXPECT_EQ(res[i].mean_speed_mps, alone.mean_speed_mps);
  }
  // different seeds give different noise, hence different trajectories
  EXPECT_NE(res[0].trajectory_hash, alone.trajectory_hash);
  ASSERT_EQ(other.size(), 4u);
  for (const auto& r : other) EXPECT_EQ(r.status, EpisodeStatus::Ok);
}

TEST(Farm, RejectsARequestWithoutController) {
  Farm farm(1);
  EXPECT_THROW(farm.run_episodes({EpisodeRequest{}}), std::invalid_argument);
}
