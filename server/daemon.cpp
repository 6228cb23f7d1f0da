#include "server/daemon.h"

#include "server/handler.h"
#include "server/net.h"
#include "server/protocol.h"
#include "sim/files/files.h"
#include "sim/runner.h"
#include "sim/walkers.h"

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <thread>

namespace server {
namespace {

using Clock = std::chrono::steady_clock;
namespace net = boost::asio;

// What the loop publishes for the publisher thread.
struct Signal {
  std::mutex mutex;
  std::condition_variable cv;
  unsigned long ticks = 0;
  bool stop = false;
};

}  // namespace

int RunDaemon(const ServerOptions& options) {
  // The world: the named scenario file, else the default shipped one.
  auto scenario = options.scenario_file.empty() ? sim::LoadShippedScenario(sim::kDefaultScenario)
                                                : sim::LoadScenarioFile(options.scenario_file);
  if (!scenario) {
    std::cerr << "guidanced: " << scenario.error << "\n";
    return 2;
  }
  auto robot = sim::LoadRobotModel(scenario.value->robot_model);
  if (!robot) {
    std::cerr << "guidanced: robot model '" << scenario.value->robot_model << "': " << robot.error << "\n";
    return 2;
  }
  sim::RunnerOptions ro;
  ro.autostart = false;
  ro.end_when_done = false;
  ro.images_in_snapshot = true;
  std::string walker_error;
  sim::Runner runner(std::move(*scenario.value), std::move(*robot.value), ro,
                     sim::MakeSourceFactory(options.walker, &walker_error));
  runner.Tick();  // a first snapshot before the first client

  Metrics metrics;
  Context context(options, [&runner] { return View{runner.Latest(), runner.CurrentScenario(), runner.CurrentRobot()}; },
                  &metrics);
  context.SetBaseScenario(runner.CurrentScenario());
  const auto hello = [&runner, &options] {
    const auto s = runner.Latest();
    return HelloJson(s.get(), *runner.CurrentScenario(), *runner.CurrentRobot(), options.default_images).dump();
  };
  Hub hub(context, hello, [&runner](sim::Command c) { runner.Push(std::move(c)); });

  net::io_context ioc(options.threads);
  ListenerHandle listener;
  try {
    listener = StartListener(ioc, hub);
  } catch (const std::exception& e) {
    std::cerr << "guidanced: cannot listen on " << options.bind << ":" << options.port << ": " << e.what() << "\n";
    return 2;
  }
  // The one line on stdout: scripts and tests read the bound port from it.
  std::printf("guidanced listening on http://%s:%d\n", options.bind.find(':') != std::string::npos
                                                          ? ("[" + options.bind + "]").c_str()
                                                          : options.bind.c_str(),
              listener.port);
  std::fflush(stdout);
  LogLine({{"event", "start"}, {"version", kVersion}, {"bind", options.bind}, {"port", listener.port},
           {"scenario", runner.CurrentScenario()->name}, {"speed", options.speed},
           {"token", context.TokenRequired() ? "required" : "none"}});

  Signal signal;
  std::atomic<bool> loop_stop{false};

  // The guidance loop: one camera frame per Tick, paced so that sim time runs at --speed.
  std::thread loop([&] {
    const double period = runner.FramePeriod();
    auto origin = Clock::now();
    double sim_elapsed = 0.0;
    int last_step = -1;
    std::string last_mode;
    while (!loop_stop.load()) {
      const auto t0 = Clock::now();
      runner.Tick();
      metrics.ObserveCycle(std::chrono::duration<double>(Clock::now() - t0).count());
      const auto s = runner.Latest();
      if (s && (s->step != last_step || last_mode != guidance::Name(s->mode))) {
        if (s->step != last_step) metrics.ObservePlanning(s->plan.planning_ms / 1000.0);
        last_step = s->step;
        last_mode = guidance::Name(s->mode);
        LogLine({{"event", "step"}, {"step", s->step}, {"t", s->t}, {"mode", last_mode},
                 {"x", s->robot.stance_pose.x}, {"y", s->robot.stance_pose.y},
                 {"plan", s->plan.status}, {"planning_ms", s->plan.planning_ms},
                 {"outcome", s->outcome}});
      }
      {
        std::lock_guard lock(signal.mutex);
        ++signal.ticks;
      }
      signal.cv.notify_all();
      if (options.speed > 0.0) {
        sim_elapsed += period;
        auto target = origin + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(sim_elapsed / options.speed));
        const auto now = Clock::now();
        if (now - target > std::chrono::seconds(1)) {
          // Far behind (a slow machine, a debugger): restart the pacing instead of racing to catch up.
          origin = now;
          sim_elapsed = 0.0;
          target = now;
        }
        std::unique_lock lock(signal.mutex);
        signal.cv.wait_until(lock, target, [&] { return loop_stop.load(); });
      }
    }
  });

  // The publisher: newest snapshot -> JSON and JPEG once, shared by every client, at most max_state_hz.
  std::thread publisher([&] {
    std::shared_ptr<const guidance::Snapshot> last;
    unsigned long last_image_seq = 0;
    const auto min_period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / options.max_state_hz));
    auto last_publish = Clock::now() - min_period;
    unsigned long seen = 0;
    for (;;) {
      {
        std::unique_lock lock(signal.mutex);
        signal.cv.wait(lock, [&] { return signal.stop || signal.ticks != seen; });
        if (signal.stop) return;
        seen = signal.ticks;
      }
      const auto wait_until = last_publish + min_period;
      if (Clock::now() < wait_until) std::this_thread::sleep_until(wait_until);
      const auto s = runner.Latest();
      if (!s || s == last) continue;
      last = s;
      last_publish = Clock::now();
      metrics.state_seq = s->seq;
      metrics.step = s->step;
      auto state = std::make_shared<const std::string>(context.StateText(s));
      std::shared_ptr<const std::string> left, right;
      if (s->image_seq != last_image_seq) {
        if (hub.WantsLeft() && s->left)
          left = EncodeImageFrame(s->image_seq, "left", *s->left, options.jpeg_quality);
        if (hub.WantsRight() && s->right)
          right = EncodeImageFrame(s->image_seq, "right", *s->right, options.jpeg_quality);
        if (left || right) last_image_seq = s->image_seq;
      }
      hub.Publish(std::move(state), std::move(left), std::move(right));
    }
  });

  // SIGINT/SIGTERM: stop the robot, close every client with a close frame, then stop.
  net::signal_set signals(ioc, SIGINT, SIGTERM);
  net::steady_timer drain(ioc);
  Clock::time_point shutdown_start;
  std::function<void()> wait_drained = [&] {
    if (metrics.ws_clients.load() == 0 || Clock::now() - shutdown_start > std::chrono::milliseconds(1500)) {
      ioc.stop();
      return;
    }
    drain.expires_after(std::chrono::milliseconds(20));
    drain.async_wait([&](boost::system::error_code) { wait_drained(); });
  };
  signals.async_wait([&](boost::system::error_code ec, int signo) {
    if (ec) return;
    LogLine({{"event", "shutdown"}, {"signal", signo}});
    runner.Push(sim::Stop{});
    listener.stop_accepting();
    hub.CloseAll();
    shutdown_start = Clock::now();
    wait_drained();
  });

  std::vector<std::thread> workers;
  for (int i = 1; i < options.threads; ++i) workers.emplace_back([&ioc] { ioc.run(); });
  ioc.run();
  for (auto& w : workers) w.join();

  // Let the step in progress finish so that the robot stands (bounded by one step at --speed).
  const auto robot_model = runner.CurrentRobot();
  const double step_s = robot_model ? robot_model->cycle.duration_s : 1.0;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                           options.speed > 0.0 ? step_s / options.speed + 0.5 : 2.0));
  while (Clock::now() < deadline) {
    const auto s = runner.Latest();
    if (!s || s->mode != guidance::Mode::kWalking) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  loop_stop = true;
  {
    std::lock_guard lock(signal.mutex);
    signal.stop = true;
  }
  signal.cv.notify_all();
  loop.join();
  publisher.join();
  const auto s = runner.Latest();
  LogLine({{"event", "exit"}, {"mode", s ? guidance::Name(s->mode) : "?"}, {"step", s ? s->step : 0}});
  return 0;
}

}  // namespace server
