#include "app/supervisor.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "core/clock.h"
#include "core/log.h"

namespace hullcast::app {

struct Supervisor::Child {
  ChildSpec spec;
  pid_t pid = -1;
  int out_fd = -1;          // read end of the child's stdout+stderr
  std::string partial;      // an incomplete last line
  int restarts = 0;
  int last_exit_status = 0;
  int backoff_ms = 0;
  int64_t started_ns = 0;
  int64_t restart_at_ns = 0;  // 0 = not waiting for a restart
};

Status SupervisorOptions::Validate() const {
  if (initial_backoff_ms <= 0) return InvalidArgumentError("initial_backoff_ms must be > 0");
  if (max_backoff_ms < initial_backoff_ms) return InvalidArgumentError("max_backoff_ms must be >= initial_backoff_ms");
  if (shutdown_grace_ms < 0) return InvalidArgumentError("shutdown_grace_ms must be >= 0");
  return Status::Ok();
}

std::string SelfExecutable() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return "hullcast";
  buf[n] = '\0';
  return buf;
}

Supervisor::Supervisor(SupervisorOptions options) : options_(options) {}

Supervisor::~Supervisor() {
  Shutdown();
  for (Child* c : children_) delete c;
}

Status Supervisor::Start(const std::vector<ChildSpec>& children) {
  HC_RETURN_IF_ERROR(options_.Validate());
  for (const auto& spec : children) {
    auto* child = new Child();
    child->spec = spec;
    child->backoff_ms = options_.initial_backoff_ms;
    children_.push_back(child);
    HC_RETURN_IF_ERROR(Spawn(*child));
  }
  return Status::Ok();
}

void Supervisor::WriteState() const {
  if (options_.state_file.empty()) return;
  std::ostringstream j;
  j << "{\"supervisor_pid\":" << getpid() << ",\"children\":[";
  for (size_t i = 0; i < children_.size(); ++i) {
    const Child* c = children_[i];
    std::string name;
    for (char ch : c->spec.name) {
      if (ch == '"' || ch == '\\') name += '\\';
      name += ch;
    }
    j << (i ? "," : "") << "{\"name\":\"" << name << "\",\"pid\":" << c->pid
      << ",\"running\":" << (c->pid > 0 ? "true" : "false") << ",\"restarts\":" << c->restarts
      << ",\"last_exit_status\":" << c->last_exit_status << "}";
  }
  j << "]}\n";
  const std::string tmp = options_.state_file + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << j.str();
    if (!out) {
      Log("studio")->warn("state file {}: cannot write", tmp);
      return;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, options_.state_file, ec);
  if (ec) Log("studio")->warn("state file {}: {}", options_.state_file, ec.message());
}

Status Supervisor::Spawn(Child& child) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return IoError(std::string("pipe: ") + std::strerror(errno));
  std::vector<char*> argv;
  for (auto& a : child.spec.argv) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return IoError(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    // Child: its own process group (the terminal's Ctrl-C reaches the
    // supervisor only, which shuts down in order), killed if the supervisor dies.
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGPIPE, SIG_DFL);
    execv(argv[0], argv.data());
    std::fprintf(stderr, "exec %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  close(fds[1]);
  fcntl(fds[0], F_SETFL, fcntl(fds[0], F_GETFL) | O_NONBLOCK);
  child.pid = pid;
  child.out_fd = fds[0];
  child.started_ns = MonotonicNanos();
  child.restart_at_ns = 0;
  Log("studio")->info("started {} (pid {})", child.spec.name, pid);
  WriteState();
  return Status::Ok();
}

void Supervisor::ForwardOutput(Child& child, bool flush_all) {
  if (child.out_fd < 0) return;
  char buf[8192];
  for (;;) {
    const ssize_t n = read(child.out_fd, buf, sizeof(buf));
    if (n > 0) {
      child.partial.append(buf, static_cast<size_t>(n));
      continue;
    }
    if (n == 0) {  // EOF: the child closed its output (it exited)
      close(child.out_fd);
      child.out_fd = -1;
      flush_all = true;
    }
    break;  // EAGAIN or EOF
  }
  size_t start = 0;
  for (size_t nl; (nl = child.partial.find('\n', start)) != std::string::npos; start = nl + 1) {
    if (options_.prefix_logs) std::cout << '[' << child.spec.name << "] ";
    std::cout.write(child.partial.data() + start, static_cast<std::streamsize>(nl - start)) << '\n';
  }
  child.partial.erase(0, start);
  if (flush_all && !child.partial.empty()) {
    if (options_.prefix_logs) std::cout << '[' << child.spec.name << "] ";
    std::cout << child.partial << '\n';
    child.partial.clear();
  }
  std::cout.flush();
}

void Supervisor::Poll(int timeout_ms) {
  std::vector<pollfd> fds;
  std::vector<Child*> owners;
  for (Child* c : children_) {
    if (c->out_fd >= 0) {
      fds.push_back({c->out_fd, POLLIN, 0});
      owners.push_back(c);
    }
  }
  ::poll(fds.data(), fds.size(), timeout_ms);
  for (size_t i = 0; i < fds.size(); ++i) {
    if (fds[i].revents) ForwardOutput(*owners[i], false);
  }
  // Reap exits.
  for (Child* c : children_) {
    if (c->pid <= 0) continue;
    int status = 0;
    const pid_t r = waitpid(c->pid, &status, WNOHANG);
    if (r != c->pid) continue;
    ForwardOutput(*c, true);
    c->pid = -1;
    c->last_exit_status = status;
    if (shutting_down_) continue;
    const int64_t now = MonotonicNanos();
    if ((now - c->started_ns) / 1000000 > options_.stable_after_ms) c->backoff_ms = options_.initial_backoff_ms;
    std::string how = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status))
                                          : "exited with status " + std::to_string(WEXITSTATUS(status));
    Log("studio")->warn("{} {}; restarting in {} ms", c->spec.name, how, c->backoff_ms);
    c->restart_at_ns = now + int64_t{c->backoff_ms} * 1000000;
    c->backoff_ms = std::min(c->backoff_ms * 2, options_.max_backoff_ms);
    WriteState();
  }
  // Restarts whose backoff has passed.
  for (Child* c : children_) {
    if (c->pid > 0 || c->restart_at_ns == 0 || shutting_down_) continue;
    if (MonotonicNanos() < c->restart_at_ns) continue;
    if (c->out_fd >= 0) {
      close(c->out_fd);
      c->out_fd = -1;
    }
    ++c->restarts;
    if (c->spec.restart_argv) {
      std::vector<std::string> argv = c->spec.restart_argv();
      if (!argv.empty()) c->spec.argv = std::move(argv);
    }
    Status s = Spawn(*c);
    if (!s.ok()) {
      Log("studio")->error("restarting {}: {}", c->spec.name, s.ToString());
      c->restart_at_ns = MonotonicNanos() + int64_t{c->backoff_ms} * 1000000;
    }
  }
}

void Supervisor::Shutdown() {
  if (shutting_down_) return;
  shutting_down_ = true;
  for (auto it = children_.rbegin(); it != children_.rend(); ++it) {
    Child* c = *it;
    if (c->pid <= 0) continue;
    kill(c->pid, SIGTERM);
    const Deadline deadline(std::chrono::milliseconds(options_.shutdown_grace_ms));
    while (c->pid > 0) {
      int status = 0;
      const pid_t r = waitpid(c->pid, &status, WNOHANG);
      if (r == c->pid) {
        c->pid = -1;
        c->last_exit_status = status;
        break;
      }
      if (deadline.Expired()) {
        Log("studio")->warn("{} did not stop within {} ms; killing it", c->spec.name, options_.shutdown_grace_ms);
        kill(c->pid, SIGKILL);
        waitpid(c->pid, &status, 0);
        c->pid = -1;
        break;
      }
      if (c->out_fd >= 0) {
        pollfd p{c->out_fd, POLLIN, 0};
        ::poll(&p, 1, 20);
        ForwardOutput(*c, false);
      } else {
        ::poll(nullptr, 0, 20);
      }
    }
    ForwardOutput(*c, true);
    Log("studio")->info("stopped {}", c->spec.name);
  }
  WriteState();
}

std::vector<ChildStatus> Supervisor::Children() const {
  std::vector<ChildStatus> out;
  for (const Child* c : children_) {
    out.push_back({c->spec.name, c->pid, c->restarts, c->last_exit_status, c->pid > 0});
  }
  return out;
}

int Supervisor::total_restarts() const {
  int n = 0;
  for (const Child* c : children_) n += c->restarts;
  return n;
}

}  // namespace hullcast::app
