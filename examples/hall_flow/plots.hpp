// SPDX-License-Identifier: MIT
#pragma once
// The plots a finished run (and --reanalyse) makes of itself: scripts/plot_flow.py (flow curves,
// DIR/flow.png) and scripts/plot_heap.py (heap profile per sector, DIR/heap.png), run by the
// Python named by the environment variable GRANULE_PYTHON, else /usr/bin/python3 (the system's,
// with Debian's python3-matplotlib; a `python3` on PATH may be another build without it).
// A plot that cannot be made or fails never changes the run's exit status: the summary records
//   "plots"          {name: file}    the plots written
//   "plots_skipped"  {name: reason}  not attempted (--no-plots, no Python or matplotlib, nothing
//                                    to plot yet)
//   "plots_failed"   {name: reason}  attempted and failed (the script's status and last line)
//   "plot_commands"  {name: command} the command that makes (or remakes) each plot
// and the caller prints one line for a missing Python or matplotlib and one per failed plot.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

extern char** environ;

namespace hall {

/// What running a command gave: its exit status (-1: it could not start; 128 + N: killed by
/// signal N, or timed out) and the end of its output (stdout and stderr together).
struct CommandResult {
  int status = -1;
  bool timed_out = false;
  std::string output;  ///< at most the last 4 kB
};

/// Runs argv (argv[0] a path, no shell) with stdin from /dev/null, its output captured, for at
/// most `timeout_s` seconds (then it is killed).
inline CommandResult run_command(const std::vector<std::string>& argv, double timeout_s) {
  CommandResult r;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    r.output = "cannot create a pipe";
    return r;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  // the child starts with the default signal actions (this process catches SIGINT, SIGPIPE...)
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t all;
  sigfillset(&all);
  posix_spawnattr_setsigdefault(&attr, &all);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, args[0], &fa, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    r.output = std::string("cannot run ") + argv[0] + ": " + std::strerror(rc);
    return r;
  }
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  char buf[4096];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      r.timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (n < 0 && errno != EINTR) break;
    if (n <= 0) continue;
    const ssize_t got = ::read(fds[0], buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;  // end of output: the child closed it (it has ended, or soon will)
    r.output.append(buf, static_cast<std::size_t>(got));
    if (r.output.size() > 4096) r.output.erase(0, r.output.size() - 4096);
  }
  ::close(fds[0]);
  int ws = 0;
  for (;;) {  // a child that closed its output early still gets no more than the deadline
    const pid_t w = ::waitpid(pid, &ws, WNOHANG);
    if (w == pid || (w < 0 && errno != EINTR)) break;
    if (std::chrono::steady_clock::now() >= deadline) {
      r.timed_out = true;
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &ws, 0) < 0 && errno == EINTR) {
      }
      break;
    }
    ::usleep(10000);
  }
  r.status = WIFEXITED(ws) ? WEXITSTATUS(ws) : WIFSIGNALED(ws) ? 128 + WTERMSIG(ws) : -1;
  return r;
}

/// The last non-empty line of a command's output.
inline std::string last_line(const std::string& out) {
  std::size_t end = out.find_last_not_of(" \n\r\t");
  if (end == std::string::npos) return {};
  const std::size_t begin = out.rfind('\n', end);
  return out.substr(begin == std::string::npos ? 0 : begin + 1,
                    end + 1 - (begin == std::string::npos ? 0 : begin + 1));
}

/// The Python that makes the plots: $GRANULE_PYTHON, else /usr/bin/python3.
inline std::string plot_python() {
  const char* env = std::getenv("GRANULE_PYTHON");
  return env && *env ? std::string(env) : std::string("/usr/bin/python3");
}

/// A command line for a person to copy: arguments with characters a shell would interpret quoted.
inline std::string shell_line(const std::vector<std::string>& argv) {
  std::string s;
  for (const std::string& a : argv) {
    if (!s.empty()) s += ' ';
    if (!a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                          "0123456789_-./=:+,@%") == std::string::npos) {
      s += a;
      continue;
    }
    s += '\'';
    for (char ch : a) s += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    s += '\'';
  }
  return s;
}

struct PlotOutcome {
  nlohmann::json made = nlohmann::json::object();     ///< name -> file (relative to DIR)
  nlohmann::json skipped = nlohmann::json::object();  ///< name -> reason
  nlohmann::json failed = nlohmann::json::object();   ///< name -> reason
  nlohmann::json commands = nlohmann::json::object(); ///< name -> command line
  std::vector<std::string> messages;  ///< lines for stderr: a missing Python, failed plots
  /// Puts the outcome into a summary.
  void record(nlohmann::json& summary) const {
    summary["plots"] = made;
    summary["plots_skipped"] = skipped;
    summary["plots_failed"] = failed;
    summary["plot_commands"] = commands;
  }
};

/// Makes DIR/flow.png and DIR/heap.png for the run whose summary (already written to
/// DIR/summary.json) is `summary`; `skip_reason` non-empty: none is attempted, for that reason.
/// A plot with nothing to show (no flow record before the plug removal, no heap on the plate) is
/// skipped with its reason. `timeout_s`: the longest a script may take.
inline PlotOutcome make_plots(const std::string& dir, const nlohmann::json& summary,
                              const std::string& scripts_dir, const std::string& skip_reason,
                              double timeout_s = 300.0) {
  PlotOutcome o;
  const std::string py = plot_python();
  struct Plot {
    const char* name;
    const char* script;
    const char* file;
    std::string nothing;  // why there is nothing to plot (empty: something)
  };
  std::vector<Plot> plots = {{"flow", "plot_flow.py", "flow.png", ""},
                             {"heap", "plot_heap.py", "heap.png", ""}};
  if (!summary.contains("plug_open_s") || summary["plug_open_s"].is_null())
    plots[0].nothing = "no flow record: the plug has not been removed";
  std::size_t heap_particles = 0;
  if (summary.contains("aor_detail") && summary["aor_detail"].contains("particles") &&
      summary["aor_detail"]["particles"].is_number_unsigned())
    heap_particles = summary["aor_detail"]["particles"].get<std::size_t>();
  if (heap_particles < 10) plots[1].nothing = "no heap on the plate (fewer than 10 particles)";
  std::vector<std::vector<std::string>> argv;
  for (const Plot& p : plots) {
    argv.push_back({py, scripts_dir + "/" + p.script, dir, "-o", dir + "/" + p.file});
    o.commands[p.name] = shell_line(argv.back());
  }
  auto skip_all = [&](const std::string& why) {
    for (const Plot& p : plots) o.skipped[p.name] = p.nothing.empty() ? why : p.nothing;
  };
  if (!skip_reason.empty()) {  // --no-plots, a stopped run: that reason for every plot
    for (const Plot& p : plots) o.skipped[p.name] = skip_reason;
    return o;
  }
  bool any = false;
  for (const Plot& p : plots) any = any || p.nothing.empty();
  if (!any) {
    skip_all("");
    return o;
  }
  std::string missing;
  for (const Plot& p : plots)
    if (!std::filesystem::exists(scripts_dir + "/" + p.script))
      missing = "the plotting script " + scripts_dir + "/" + p.script + " is missing";
  if (missing.empty() && ::access(py.c_str(), X_OK) != 0)
    missing = "no Python at " + py;
  if (missing.empty()) {
    const CommandResult probe = run_command({py, "-c", "import matplotlib, numpy"}, 60.0);
    if (probe.status != 0)
      missing = py + " cannot import matplotlib and numpy" +
                (probe.timed_out ? std::string(" (timed out)") : std::string());
  }
  if (!missing.empty()) {
    skip_all(missing);
    std::string cmds;
    for (std::size_t k = 0; k < plots.size(); ++k)
      if (plots[k].nothing.empty())
        cmds += (cmds.empty() ? "" : "; ") + o.commands[plots[k].name].get<std::string>();
    o.messages.push_back("hall_flow: note: plots skipped: " + missing +
                         " (GRANULE_PYTHON names another Python; Debian: python3-matplotlib); "
                         "make them later with: " + cmds);
    return o;
  }
  for (std::size_t k = 0; k < plots.size(); ++k) {
    const Plot& p = plots[k];
    if (!p.nothing.empty()) {
      o.skipped[p.name] = p.nothing;
      continue;
    }
    const CommandResult r = run_command(argv[k], timeout_s);
    if (r.status == 0 && std::filesystem::exists(dir + "/" + p.file)) {
      o.made[p.name] = p.file;
      continue;
    }
    std::string why = r.timed_out  ? std::string(p.script) + " timed out"
                      : r.status == 0 ? std::string(p.script) + " wrote no " + p.file
                                      : std::string(p.script) + " exited with status " +
                                            std::to_string(r.status);
    if (const std::string line = last_line(r.output); !line.empty()) why += ": " + line;
    o.failed[p.name] = why;
    o.messages.push_back("hall_flow: warning: plot " + std::string(p.file) + " failed (the run's "
                         "results stand): " + why);
  }
  return o;
}

}  // namespace hall
