// `aippms serve` and `aippms world`: the line protocol (protocol.hpp) on stdin/stdout, or on a local
// socket for processes that connect (a robot, a simulator). One thread per connection; sessions belong to
// the server, so a client that reconnects finds its sessions again.
#include <arpa/inet.h>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fmt/format.h>
#include <list>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <string>
#include <sys/socket.h>
#include <sys/un.h>
#include <thread>
#include <unistd.h>

#include "aippms/core/error.hpp"
#include "aippms/host/protocol.hpp"
#include "aippms/core/stop.hpp"
#include "cli.hpp"
#include "progress.hpp"

namespace aippms::cli {

namespace {

// How often blocked reads look at the stop flag: SIGTERM ends the server within about this long (plus
// the planning iteration in flight).
constexpr int poll_ms = 100;

// Reads lines from a file descriptor, at most `limit` bytes each; a longer line is skipped to its end
// and reported as too long. Returns false at the end of the input or on a stop request.
class LineReader {
 public:
  LineReader(int fd, std::size_t limit) : fd_(fd), limit_(limit) {}
  enum class Result { line, too_long, end };
  Result next(std::string& line) {
    line.clear();
    bool overflow = false;
    for (;;) {
      const auto newline = buffer_.find('\n', scanned_);
      if (newline != std::string::npos) {
        if (!overflow) line.assign(buffer_, 0, newline);
        buffer_.erase(0, newline + 1);
        scanned_ = 0;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        return overflow ? Result::too_long : Result::line;
      }
      if (buffer_.size() > limit_) {
        overflow = true;  // keep reading to the end of the line, holding none of it
        buffer_.clear();
      }
      scanned_ = buffer_.size();
      if (!fill()) {
        if (overflow) return Result::too_long;
        if (buffer_.empty()) return Result::end;
        line = std::move(buffer_);  // a last line without its newline
        buffer_.clear();
        scanned_ = 0;
        return Result::line;
      }
    }
  }

 private:
  bool fill() {
    char chunk[65536];
    for (;;) {
      if (stop_requested()) return false;
      pollfd p{fd_, POLLIN, 0};
      const int ready = ::poll(&p, 1, poll_ms);
      if (ready < 0 && errno == EINTR) continue;
      if (ready < 0) return false;
      if (ready == 0) continue;
      const ssize_t got = ::read(fd_, chunk, sizeof chunk);
      if (got < 0 && (errno == EINTR || errno == EAGAIN)) continue;
      if (got <= 0) return false;
      buffer_.append(chunk, static_cast<std::size_t>(got));
      return true;
    }
  }
  int fd_;
  std::size_t limit_;
  std::string buffer_;
  std::size_t scanned_ = 0;
};

// Writes all of `text` and a newline; false if the peer is gone.
bool write_line(int fd, std::string text, bool socket) {
  text.push_back('\n');
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t wrote = socket ? ::send(fd, text.data() + done, text.size() - done, MSG_NOSIGNAL)
                                 : ::write(fd, text.data() + done, text.size() - done);
    if (wrote < 0 && errno == EINTR) continue;
    if (wrote <= 0) return false;
    done += static_cast<std::size_t>(wrote);
  }
  return true;
}

void serve_stream(ProtocolServer& server, int in, int out, std::size_t limit, bool socket) {
  LineReader reader(in, limit);
  std::string line;
  for (;;) {
    const auto result = reader.next(line);
    if (result == LineReader::Result::end) return;
    if (result == LineReader::Result::line && line.find_first_not_of(" \t") == std::string::npos) continue;
    std::string response =
        result == LineReader::Result::too_long
            ? protocol_error_line("too_large", fmt::format("the line is longer than {} bytes (--max-line-bytes)", limit))
            : server.handle(line);
    if (!write_line(out, std::move(response), socket)) return;
  }
}

struct Address {
  bool unix_socket = false;
  std::string host;  // numeric IPv4
  int port = 0;
  std::string path;
};

Address parse_address(const std::string& text) {
  Address a;
  const auto colon = text.rfind(':');
  if (text.find('/') != std::string::npos || colon == std::string::npos) {
    a.unix_socket = true;
    a.path = text;
    if (a.path.size() >= sizeof(sockaddr_un::sun_path))
      throw UsageError(fmt::format("--listen {}: a Unix socket path has at most {} characters", text,
                                   sizeof(sockaddr_un::sun_path) - 1));
    return a;
  }
  a.host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  in_addr probe{};
  if (::inet_pton(AF_INET, a.host.c_str(), &probe) != 1)
    throw UsageError(fmt::format("--listen {}: expected HOST:PORT with a numeric IPv4 host (127.0.0.1), or a Unix "
                                 "socket path", text));
  char* end = nullptr;
  const long value = std::strtol(port.c_str(), &end, 10);
  if (port.empty() || *end != '\0' || value < 0 || value > 65535)
    throw UsageError(fmt::format("--listen {}: the port is an integer in [0, 65535] (0: any free port)", text));
  a.port = static_cast<int>(value);
  return a;
}

int listen_on(const Address& a, bool allow_remote, std::string& shown) {
  if (a.unix_socket) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, a.path.c_str(), sizeof address.sun_path - 1);
    ::unlink(a.path.c_str());  // a socket file left by an earlier server
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 || ::listen(fd, 16) != 0)
      throw UsageError(fmt::format("--listen {}: cannot listen there ({})", a.path, std::strerror(errno)));
    shown = a.path;
    return fd;
  }
  in_addr host{};
  ::inet_pton(AF_INET, a.host.c_str(), &host);
  if ((ntohl(host.s_addr) >> 24) != 127 && !allow_remote)
    throw UsageError(fmt::format("--listen {}:{} is not a loopback address: the server runs any plugin a client "
                                 "names, so it listens on 127.0.0.1 unless --allow-remote says otherwise",
                                 a.host, a.port));
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int yes = 1;
  if (fd >= 0) ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr = host;
  address.sin_port = htons(static_cast<std::uint16_t>(a.port));
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 || ::listen(fd, 16) != 0)
    throw UsageError(fmt::format("--listen {}:{}: cannot listen there ({})", a.host, a.port, std::strerror(errno)));
  socklen_t length = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  shown = fmt::format("{}:{}", a.host, ntohs(address.sin_port));
  return fd;
}

// Accepts connections until a stop request, each served on its own thread.
void serve_socket(ProtocolServer& server, int listener, std::size_t limit, int max_connections) {
  struct Connection {
    std::thread thread;
    std::atomic<bool> finished{false};
    int fd = -1;
  };
  std::list<Connection> connections;
  while (!stop_requested()) {
    pollfd p{listener, POLLIN, 0};
    const int ready = ::poll(&p, 1, poll_ms);
    for (auto it = connections.begin(); it != connections.end();) {  // reap the finished
      if (it->finished) {
        it->thread.join();
        ::close(it->fd);
        it = connections.erase(it);
      } else {
        ++it;
      }
    }
    if (ready <= 0) continue;
    const int fd = ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    const int yes = 1;  // a response is one write: send it now, not when the next one would fill a packet
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
    if (static_cast<int>(connections.size()) >= max_connections) {
      write_line(fd, protocol_error_line("too_many_connections",
                                         fmt::format("{} clients are connected, the most this server takes",
                                                     connections.size())),
                 true);
      ::close(fd);
      continue;
    }
    Connection& c = connections.emplace_back();
    c.fd = fd;
    c.thread = std::thread([&server, &c, limit] {
      serve_stream(server, c.fd, c.fd, limit, true);
      c.finished = true;
    });
  }
  for (auto& c : connections) {
    ::shutdown(c.fd, SHUT_RDWR);
    c.thread.join();
    ::close(c.fd);
  }
}

int serve(const std::vector<std::string>& args, const std::string& command, const std::string& role) {
  po::options_description options(command + " options");
  options.add_options()
      ("listen", po::value<std::string>(),
       "serve on a socket instead of stdin/stdout: 127.0.0.1:PORT (PORT 0: any free port) or a Unix socket path")
      ("allow-remote", "allow a --listen address that is not the loopback")
      ("max-line-bytes", po::value<std::string>()->default_value("16777216"),
       "the longest request line; a longer one is answered with a too_large error")
      ("max-sessions", po::value<std::string>()->default_value("1000"), "sessions open at once")
      ("max-connections", po::value<std::string>()->default_value("64"), "clients connected at once (--listen)");
  po::variables_map values;
  if (!parse("aippms " + command + " [--listen ADDRESS] [options]", options, {}, args, values)) return 0;
  const auto limit = static_cast<std::size_t>(integer_option(values, "max-line-bytes", 1024, 1ULL << 34));
  ProtocolLimits limits;
  limits.max_sessions = static_cast<std::size_t>(integer_option(values, "max-sessions", 1, 1000000));
  const int max_connections = static_cast<int>(integer_option(values, "max-connections", 1, 4096));
  std::optional<Address> address;
  if (values.count("listen")) address = parse_address(values["listen"].as<std::string>());

  const Registry registry = load_registry(values);
  print_diagnostics(registry);
  ProtocolServer server(registry, role, limits);
  install_interrupt_handler();
  // A client that closes its end makes a write fail (EPIPE), which ends that stream, not the process.
  std::signal(SIGPIPE, SIG_IGN);
  if (!address) {
    serve_stream(server, STDIN_FILENO, STDOUT_FILENO, limit, false);
  } else {
    std::string shown;
    const int listener = listen_on(*address, values.count("allow-remote") > 0, shown);
    fmt::print(stderr, "aippms {}: listening on {}{}\n", command, shown,
               address->unix_socket ? " (a Unix socket)" : (address->host.rfind("127.", 0) == 0 ? " (loopback only)" : ""));
    // The address on stdout as JSON, for a script that started the server with port 0.
    fmt::print("{{\"listening\": \"{}\"}}\n", shown);
    std::fflush(stdout);
    serve_socket(server, listener, limit, max_connections);
    ::close(listener);
    if (address->unix_socket) ::unlink(address->path.c_str());
  }
  return stop_requested() ? interrupted_exit_status() : 0;
}

}  // namespace

int serve_command(const std::vector<std::string>& args) { return serve(args, "serve", "planner"); }
int world_command(const std::vector<std::string>& args) { return serve(args, "world", "world"); }

}  // namespace aippms::cli
