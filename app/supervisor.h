// Process supervisor for `hullcast studio`: starts each daemon of the room as
// its own process (the same code path as a multi-host deployment, only on
// loopback), prefixes their log lines, restarts a daemon that dies with
// exponential backoff, and shuts everything down in reverse order on request.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/status.h"

namespace hullcast::app {

struct ChildSpec {
  std::string name;               // log prefix: "sim", "capture", "recon", ...
  std::vector<std::string> argv;  // argv[0] is the program path
  // When set, the argv of a restart (called at each restart). Why: a first
  // start may do what a restart must not — the capture daemon learns its
  // background from the empty stage once; a restarted one must reuse the
  // saved models, the stage is no longer empty.
  std::function<std::vector<std::string>()> restart_argv;
};

struct SupervisorOptions {
  // Backoff after an unexpected exit: initial, doubled up to the maximum; reset
  // once a child has stayed up for `stable_after_ms`.
  int initial_backoff_ms = 250;
  int max_backoff_ms = 8000;
  int stable_after_ms = 20000;
  // On shutdown: SIGTERM, then SIGKILL after this grace period.
  int shutdown_grace_ms = 5000;
  bool prefix_logs = true;
  // When set, a JSON document of every child (name, pid, restarts, running,
  // last exit) is written here, atomically (temporary file + rename), after
  // each start and exit: tools and tests find the daemons' pids in it.
  std::string state_file;
  Status Validate() const;
};

struct ChildStatus {
  std::string name;
  pid_t pid = -1;
  int restarts = 0;
  int last_exit_status = 0;  // as waitpid reports it
  bool running = false;
};

class Supervisor {
 public:
  explicit Supervisor(SupervisorOptions options = {});
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  // Starts the children in order. A child that cannot be started is an error.
  Status Start(const std::vector<ChildSpec>& children);
  // Reaps exits, restarts children whose backoff has passed, forwards log
  // lines; waits at most `timeout_ms` for activity. Call it in a loop.
  void Poll(int timeout_ms);
  // SIGTERM in reverse start order, SIGKILL after the grace period.
  void Shutdown();
  std::vector<ChildStatus> Children() const;
  int total_restarts() const;

 private:
  struct Child;
  Status Spawn(Child& child);
  void ForwardOutput(Child& child, bool flush_all);
  void WriteState() const;
  SupervisorOptions options_;
  std::vector<Child*> children_;
  bool shutting_down_ = false;
};

// Path of the running executable (children are started from the same binary).
std::string SelfExecutable();

}  // namespace hullcast::app
