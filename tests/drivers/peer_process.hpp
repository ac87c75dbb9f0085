#pragma once
/// @file A protocol peer in its own process for driver tests: started with pipes on stdin and
/// stdout, it prints "PORT <n>" once it listens on 127.0.0.1 (a free port it picked), takes
/// commands on stdin, and ends when its stdin closes. The destructor stops it (stdin closed,
/// then SIGKILL if it has not exited within a second).
#include <sys/types.h>

#include <string>
#include <vector>

namespace trackpick::test {

class PeerProcess {
 public:
  /// Start `argv` (argv[0] is the program path). @throws std::runtime_error when the peer does
  /// not announce its port within `startup_timeout_s`.
  explicit PeerProcess(const std::vector<std::string>& argv, double startup_timeout_s = 20.0);
  ~PeerProcess();
  PeerProcess(const PeerProcess&) = delete;
  PeerProcess& operator=(const PeerProcess&) = delete;

  int port() const noexcept { return port_; }
  /// Send one command line.
  void send(const std::string& line);
  /// The next line the peer prints that starts with `prefix` (other lines are skipped); empty
  /// when none came within `timeout_s`.
  std::string wait_line(const std::string& prefix, double timeout_s);
  /// Every line the peer prints until it has printed nothing for `quiet_s` (in their order).
  std::vector<std::string> read_lines(double quiet_s);
  /// Kill at once (SIGKILL) and reap.
  void kill();
  /// Wait up to `timeout_s` for the peer to end by itself (e.g. after "exit") and reap it: once
  /// true, every socket it held is closed. False when it still runs.
  bool wait_exit(double timeout_s);
  bool alive() const noexcept { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
  int in_fd_ = -1;   // our end of the peer's stdin
  int out_fd_ = -1;  // our end of the peer's stdout
  int port_ = 0;
  std::string partial_;  // the part of a line read so far
  bool eof_ = false;     // the peer's output closed
  // the next whole line, waiting at most `wait_ms` for each byte; false when none came
  bool next_line(std::string& line, int wait_ms);
};

/// Interpreter and directory of the Python peers (set by CMake).
std::string peer_python();
std::string peer_script(const std::string& name);

}  // namespace trackpick::test
