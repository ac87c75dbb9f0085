#include "peer_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace trackpick::test {

std::string peer_python() { return TRACKPICK_PEER_PYTHON; }
std::string peer_script(const std::string& name) {
  return std::string(TRACKPICK_PEERS_DIR) + "/" + name;
}

PeerProcess::PeerProcess(const std::vector<std::string>& argv, double startup_timeout_s) {
  int in_pipe[2], out_pipe[2];
  if (pipe2(in_pipe, O_CLOEXEC) != 0 || pipe2(out_pipe, O_CLOEXEC) != 0)
    throw std::runtime_error("peer: pipe failed");
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("peer: fork failed");
  if (pid_ == 0) {
    dup2(in_pipe[0], STDIN_FILENO);
    dup2(out_pipe[1], STDOUT_FILENO);
    execv(args[0], args.data());
    _exit(127);
  }
  ::close(in_pipe[0]);
  ::close(out_pipe[1]);
  in_fd_ = in_pipe[1];
  out_fd_ = out_pipe[0];
  signal(SIGPIPE, SIG_IGN);  // a dead peer must not kill the test on send()

  std::string line;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(startup_timeout_s));
  while (!eof_ && std::chrono::steady_clock::now() < deadline) {
    if (!next_line(line, 100)) continue;
    if (line.rfind("PORT ", 0) == 0) {
      port_ = std::stoi(line.substr(5));
      return;
    }
  }
  line += partial_;
  kill();
  throw std::runtime_error("peer " + argv.at(1) + " did not announce a port (" + line + ")");
}

PeerProcess::~PeerProcess() {
  if (in_fd_ >= 0) ::close(in_fd_);
  in_fd_ = -1;
  if (pid_ > 0) {
    for (int i = 0; i < 100; ++i) {
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  kill();
  if (out_fd_ >= 0) ::close(out_fd_);
}

void PeerProcess::send(const std::string& line) {
  const std::string l = line + "\n";
  if (in_fd_ < 0 || ::write(in_fd_, l.data(), l.size()) != static_cast<ssize_t>(l.size()))
    throw std::runtime_error("peer: cannot send '" + line + "'");
}

bool PeerProcess::next_line(std::string& line, int wait_ms) {
  while (out_fd_ >= 0 && !eof_) {
    pollfd p{out_fd_, POLLIN, 0};
    if (poll(&p, 1, wait_ms) <= 0) return false;
    char c = 0;
    if (::read(out_fd_, &c, 1) <= 0) {
      eof_ = true;  // the peer closed its output (it ended)
      return false;
    }
    if (c != '\n') {
      partial_.push_back(c);  // kept across calls: a line may come in pieces
      continue;
    }
    line.swap(partial_);
    partial_.clear();
    return true;
  }
  return false;
}

std::string PeerProcess::wait_line(const std::string& prefix, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(timeout_s));
  std::string line;
  while (!eof_ && std::chrono::steady_clock::now() < deadline) {
    if (!next_line(line, 50)) continue;
    if (line.rfind(prefix, 0) == 0) return line;
  }
  return {};
}

std::vector<std::string> PeerProcess::read_lines(double quiet_s) {
  std::vector<std::string> lines;
  std::string line;
  while (next_line(line, static_cast<int>(quiet_s * 1000.0))) lines.push_back(line);
  return lines;
}

bool PeerProcess::wait_exit(double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (pid_ > 0) {
    if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
      pid_ = -1;
      break;
    }
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

void PeerProcess::kill() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
  pid_ = -1;
}

}  // namespace trackpick::test
