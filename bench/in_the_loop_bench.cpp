// What driving a planner from outside costs (docs/in_the_loop.md): one step of the rover at the paper's
// settings (10 x 10, MCTS-DPW, 100 iterations, depth 5) played directly (Session + SimulatedWorld), then
// the same through the protocol in the process (JSON lines through ProtocolServer::handle), then with the
// planner behind `aippms serve` on a loopback socket; and the round trip of the cheapest request over
// that socket. Whole episodes are played over and over (a reset when one ends), so a step is an average
// over the episode's beliefs.
//   build/bin/aippms_bench --benchmark_filter=Loop
#include <benchmark/benchmark.h>

#include <arpa/inet.h>
#include <csignal>
#include <fcntl.h>
#include <netinet/tcp.h>
#include <spawn.h>
#include <sys/wait.h>
#include <memory>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/socket.h>
#include <unistd.h>

#include "aippms/core/observation_text.hpp"
#include "aippms/host/protocol.hpp"
#include "aippms/run/session.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/run/world.hpp"

extern char** environ;

namespace {

using namespace aippms;
using nlohmann::json;

const Registry& registry() {
  static const Registry r(std::vector<std::filesystem::path>{AIPPMS_BENCH_PLUGIN_DIR});
  return r;
}

std::shared_ptr<const RunConfiguration> rover() {
  static const auto config = std::make_shared<const RunConfiguration>(configure_run(registry(), {}));
  return config;
}

void BM_LoopRoverStepDirect(benchmark::State& state) {
  const auto config = rover();
  int trial = 1;
  Session session(config, 1, trial);
  auto world = std::make_unique<SimulatedWorld>(*config, nullptr, 1, trial);  // its own instance, as in the protocol rows
  auto observation = session.problem()->make_observation();
  for (auto _ : state) {
    if (world->done()) {
      state.PauseTiming();
      session.reset(1, ++trial);
      world = std::make_unique<SimulatedWorld>(*config, nullptr, 1, trial);
      state.ResumeTiming();
    }
    const Decision d = session.act();
    world->step(d.action, *observation);
    session.observe(d.action, *observation);
  }
}
BENCHMARK(BM_LoopRoverStepDirect)->Unit(benchmark::kMicrosecond);

// The protocol's JSON for act and observe (and the world's step), in the process: the cost of the text.
void BM_LoopRoverStepProtocol(benchmark::State& state) {
  ProtocolServer planners(registry()), worlds(registry(), "world");
  const std::string p = json::parse(planners.handle(R"({"op":"create","seed":1})"))["session"];
  const std::string w = json::parse(worlds.handle(R"({"op":"create","seed":1})"))["session"];
  int trial = 1;
  bool done = false;
  for (auto _ : state) {
    if (done) {
      state.PauseTiming();
      ++trial;
      planners.handle(json{{"op", "reset"}, {"session", p}, {"trial", trial}}.dump());
      worlds.handle(json{{"op", "reset"}, {"session", w}, {"trial", trial}}.dump());
      state.ResumeTiming();
    }
    const json decision = json::parse(planners.handle(json{{"op", "act"}, {"session", p}}.dump()));
    const json step =
        json::parse(worlds.handle(json{{"op", "step"}, {"session", w}, {"action", decision["action"]["index"]}}.dump()));
    planners.handle(json{{"op", "observe"}, {"session", p}, {"action", decision["action"]["index"]},
                         {"observation", step["observation"]}}
                        .dump());
    done = step["done"];
  }
}
BENCHMARK(BM_LoopRoverStepProtocol)->Unit(benchmark::kMicrosecond);

// `aippms serve --listen 127.0.0.1:0` as a child process and a client connected to it.
class Server {
 public:
  Server() {
    int out[2];
    if (::pipe(out) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
    std::string program = AIPPMS_BENCH_CLI_PATH, serve = "serve", listen = "--listen", address = "127.0.0.1:0";
    char* argv[] = {program.data(), serve.data(), listen.data(), address.data(), nullptr};
    if (::posix_spawn(&pid_, program.c_str(), &actions, nullptr, argv, environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);
    std::string line;
    char c;
    while (::read(out[0], &c, 1) == 1 && c != '\n') line.push_back(c);
    ::close(out[0]);
    if (pid_ < 0 || line.empty()) return;
    const std::string listening = json::parse(line)["listening"];
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(std::stoi(listening.substr(listening.rfind(':') + 1))));
    ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) fd_ = -1;
    const int yes = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
  }
  ~Server() {
    if (fd_ >= 0) ::close(fd_);
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  bool ok() const { return fd_ >= 0; }
  pid_t pid() const { return pid_; }
  std::string request(const std::string& line) {
    const std::string text = line + "\n";
    ::send(fd_, text.data(), text.size(), MSG_NOSIGNAL);
    std::string response;
    char buffer[65536];
    while (response.empty() || response.back() != '\n') {
      const ssize_t got = ::recv(fd_, buffer, sizeof buffer, 0);
      if (got <= 0) break;
      response.append(buffer, static_cast<std::size_t>(got));
    }
    return response;
  }

 private:
  pid_t pid_ = -1;
  int fd_ = -1;
};

void BM_LoopRoundTripLoopback(benchmark::State& state) {
  Server server;
  if (!server.ok()) {
    state.SkipWithError("aippms serve did not start");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(server.request(R"({"op":"sessions"})"));
}
BENCHMARK(BM_LoopRoundTripLoopback)->Unit(benchmark::kMicrosecond);

// The planner behind the socket, the world in this process (as a robot's would be).
void BM_LoopRoverStepLoopback(benchmark::State& state) {
  Server server;
  if (!server.ok()) {
    state.SkipWithError("aippms serve did not start");
    return;
  }
  const auto config = rover();
  const std::string p = json::parse(server.request(R"({"op":"create","seed":1})"))["session"];
  int trial = 1;
  auto world = std::make_unique<SimulatedWorld>(*config, nullptr, 1, trial);
  auto observation = world->problem().make_observation();
  for (auto _ : state) {
    if (world->done()) {
      state.PauseTiming();
      ++trial;
      server.request(json{{"op", "reset"}, {"session", p}, {"trial", trial}}.dump());
      world = std::make_unique<SimulatedWorld>(*config, nullptr, 1, trial);
      state.ResumeTiming();
    }
    const json decision = json::parse(server.request(json{{"op", "act"}, {"session", p}}.dump()));
    const Action action = decision["action"]["index"];
    world->step(action, *observation);
    server.request(json{{"op", "observe"}, {"session", p}, {"action", action},
                        {"observation", observation_to_json(world->problem(), *observation)}}
                       .dump());
  }
}
BENCHMARK(BM_LoopRoverStepLoopback)->Unit(benchmark::kMicrosecond);

}  // namespace
