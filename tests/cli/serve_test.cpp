// `aippms serve` and `aippms world` as processes: stdin/stdout, a loopback socket and a Unix socket, a
// line too long to hold, clients that vanish mid-request, SIGTERM, and bad flags.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <csignal>
#include <fstream>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <sstream>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "support/cli_process.hpp"
#include "support/command.hpp"

namespace aippms::test {
namespace {

using nlohmann::json;

std::vector<json> lines_of(const std::string& text) {
  std::vector<json> out;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
  return out;
}

std::filesystem::path write_requests(const std::string& name, const std::string& text) {
  const auto file = fresh_dir("serve_test", name);
  std::ofstream(file) << text;
  return file;
}

TEST(CliServe, AnswersEveryLineOfStdinInOrder) {
  const auto input = write_requests("stdin", R"({"op":"create","problem":"tiger","seed":3}
{"op":"act","session":"p1"}

this is not json
{"op":"observe","session":"p1","action":"listen","observation":"left"}
{"op":"belief","session":"p1","samples":3,"seed":1}
{"op":"close","session":"p1"})");
  const auto r = run_cli("serve < " + input.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto responses = lines_of(r.out);
  ASSERT_EQ(responses.size(), 6u) << r.out;  // the blank line gets no answer
  EXPECT_EQ(responses[0]["session"], "p1");
  EXPECT_EQ(responses[1]["op"], "act");
  EXPECT_EQ(responses[2]["error"]["code"], "bad_json");
  EXPECT_EQ(responses[3]["steps"], 1);
  EXPECT_EQ(responses[4]["samples"].size(), 3u);
  EXPECT_EQ(responses[5]["closed"], "p1");
  std::filesystem::remove(input);
}

TEST(CliServe, ALineLongerThanTheLimitIsAnErrorAndTheNextLineIsServed) {
  // 100 MB on one line, then a good request: the server holds at most --max-line-bytes of it.
  const auto input = fresh_dir("serve_test", "long");
  {
    std::ofstream out(input);
    const std::string chunk(1 << 20, 'x');
    out << "{\"op\":\"";
    for (int i = 0; i < 100; ++i) out << chunk;
    out << "\"}\n{\"op\":\"sessions\"}\n";
  }
  const auto r = run_cli("world --max-line-bytes 65536 < " + input.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto responses = lines_of(r.out);
  ASSERT_EQ(responses.size(), 2u);
  EXPECT_EQ(responses[0]["error"]["code"], "too_large");
  EXPECT_EQ(responses[1]["ok"], true);
  std::filesystem::remove(input);
}

TEST(CliServe, BadFlagsAreOneLineAndExit2) {
  for (const char* args : {"serve --listen nowhere:port", "serve --listen 127.0.0.1:70000", "serve --listen 0.0.0.0:0",
                           "serve --max-line-bytes 12", "serve --frobnicate", "world --max-sessions 0"}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_EQ(line_count(r.err), 1) << args << ": " << r.err;
  }
  EXPECT_NE(run_cli("serve --listen 0.0.0.0:0").err.find("not a loopback address"), std::string::npos);
}

// A client of a server that listens on a socket.
class Client {
 public:
  explicit Client(const std::string& address) {
    if (address.find('/') != std::string::npos) {
      fd_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
      sockaddr_un a{};
      a.sun_family = AF_UNIX;
      std::strncpy(a.sun_path, address.c_str(), sizeof a.sun_path - 1);
      connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    } else {
      const auto colon = address.rfind(':');
      fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
      sockaddr_in a{};
      a.sin_family = AF_INET;
      a.sin_port = htons(static_cast<std::uint16_t>(std::stoi(address.substr(colon + 1))));
      ::inet_pton(AF_INET, address.substr(0, colon).c_str(), &a.sin_addr);
      connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    }
  }
  ~Client() { ::close(fd_); }
  bool connected() const { return connected_; }
  void send_text(const std::string& text) { ASSERT_EQ(::send(fd_, text.data(), text.size(), MSG_NOSIGNAL), static_cast<ssize_t>(text.size())); }
  json request(const json& r) {
    send_text(r.dump() + "\n");
    std::string line;
    char c;
    while (::recv(fd_, &c, 1, 0) == 1 && c != '\n') line.push_back(c);
    return line.empty() ? json() : json::parse(line);
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

// Starts `aippms ARGS --listen LISTEN` and waits for its address on stdout.
std::string start_listening(CliProcess& server) {
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (Clock::now() < deadline) {
    const std::string out = server.out();
    if (out.find('\n') != std::string::npos) return json::parse(out.substr(0, out.find('\n')))["listening"];
    if (server.wait_for(std::chrono::milliseconds(20))) break;
  }
  ADD_FAILURE() << "the server did not say where it listens: " << server.err();
  return "";
}

TEST(CliServe, SessionsOutliveTheirClientsAndSigtermStopsTheServerPromptly) {
  const auto dir = fresh_dir("serve_test", "socket");
  CliProcess server({"serve", "--listen", "127.0.0.1:0"}, dir);
  ASSERT_TRUE(server.started());
  const std::string address = start_listening(server);
  ASSERT_FALSE(address.empty());
  EXPECT_EQ(address.rfind("127.0.0.1:", 0), 0u);
  EXPECT_NE(server.err().find("loopback only"), std::string::npos) << server.err();
  std::string session;
  {
    Client first(address);
    ASSERT_TRUE(first.connected());
    session = first.request({{"op", "create"}, {"problem", "tiger"}})["session"];
    EXPECT_EQ(first.request({{"op", "act"}, {"session", session}})["ok"], true);
    first.send_text(R"({"op":"act","sess)");  // and gone, mid-request
  }
  {
    // Another client finds the session, and a client that disconnects while its act is planned does not
    // take the server down.
    Client second(address);
    ASSERT_TRUE(second.connected());
    EXPECT_EQ(second.request({{"op", "sessions"}})["sessions"], json::array({session}));
    second.send_text(json{{"op", "act"}, {"session", session}}.dump() + "\n");
  }
  Client third(address);
  ASSERT_TRUE(third.connected());
  EXPECT_EQ(third.request({{"op", "observe"}, {"session", session}, {"action", "listen"}, {"observation", "left"}})["ok"],
            true);
  const auto stopped_at = Clock::now();
  server.signal(SIGTERM);
  const auto status = server.wait_for(std::chrono::seconds(5));
  ASSERT_TRUE(status) << "still running 5 s after SIGTERM";
  EXPECT_LT(Clock::now() - stopped_at, std::chrono::seconds(2));
  EXPECT_EQ(exit_code_of(*status), 128 + SIGTERM) << server.err();
  std::filesystem::remove_all(dir);
}

TEST(CliServe, AClientBeyondMaxConnectionsGetsOneErrorLine) {
  const auto dir = fresh_dir("serve_test", "connections");
  CliProcess server({"serve", "--listen", "127.0.0.1:0", "--max-connections", "1"}, dir);
  ASSERT_TRUE(server.started());
  const std::string address = start_listening(server);
  ASSERT_FALSE(address.empty());
  Client first(address);
  ASSERT_TRUE(first.connected());
  EXPECT_EQ(first.request({{"op", "sessions"}})["ok"], true);  // the first is being served
  Client second(address);
  ASSERT_TRUE(second.connected());
  const json refused = second.request({{"op", "sessions"}});
  EXPECT_EQ(refused["error"]["code"], "too_many_connections") << refused.dump();
  EXPECT_EQ(first.request({{"op", "sessions"}})["ok"], true);  // and the first goes on
  server.signal(SIGTERM);
  ASSERT_TRUE(server.wait_for(std::chrono::seconds(5)));
  std::filesystem::remove_all(dir);
}

TEST(CliServe, TheWorldListensOnAUnixSocket) {
  const auto dir = fresh_dir("serve_test", "unix");
  std::filesystem::create_directories(dir);
  const auto path = (dir / "world.sock").string();
  CliProcess server({"world", "--listen", path}, dir / "logs");
  ASSERT_TRUE(server.started());
  ASSERT_EQ(start_listening(server), path);
  Client client(path);
  ASSERT_TRUE(client.connected());
  const json created = client.request({{"op", "create"}, {"problem", "tiger"}, {"seed", 2}});
  EXPECT_EQ(created["role"], "world");
  const json step = client.request({{"op", "step"}, {"session", created["session"]}, {"action", "listen"}});
  EXPECT_TRUE(step["observation"] == "left" || step["observation"] == "right") << step.dump();
  EXPECT_EQ(step["reward"], -1.0);
  server.signal(SIGTERM);
  ASSERT_TRUE(server.wait_for(std::chrono::seconds(5)));
  EXPECT_FALSE(std::filesystem::exists(path));  // the socket file goes with the server
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aippms::test
