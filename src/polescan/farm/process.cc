#include "polescan/farm/process.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "polescan/util/error.h"

namespace polescan::farm {
namespace {

int OpenOutput(const std::string& path) {
  if (path.empty()) return ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  return ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
}

ProcessResult FromStatus(int status, const struct rusage& usage, double seconds) {
  ProcessResult r;
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.seconds = seconds;
  r.max_rss_mb = usage.ru_maxrss / 1024.0;
  return r;
}

}  // namespace

std::string ProcessResult::Describe() const {
  if (signal != 0) return fmt::format("killed by signal {} ({})", signal, ::strsignal(signal));
  return fmt::format("exit {}", exit_code);
}

nlohmann::json ProcessResult::ToJson() const {
  return {{"exit_code", exit_code}, {"signal", signal}, {"seconds", seconds}, {"max_rss_mb", max_rss_mb}};
}

ProcessResult ProcessResult::FromJson(const nlohmann::json& json) {
  ProcessResult r;
  r.exit_code = json.at("exit_code").get<int>();
  r.signal = json.at("signal").get<int>();
  r.seconds = json.at("seconds").get<double>();
  r.max_rss_mb = json.at("max_rss_mb").get<double>();
  return r;
}

ProcessResult RunProcess(const std::vector<std::string>& argv, const std::string& stdout_path,
                         const std::string& stderr_path, int nice) {
  if (argv.empty()) throw InternalError("RunProcess: no command");
  if (nice < 0 || nice > 19) throw InternalError(fmt::format("RunProcess: niceness {} is not in [0, 19]", nice));
  const int out = OpenOutput(stdout_path);
  const int err = OpenOutput(stderr_path);
  const int in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (out < 0 || err < 0 || in < 0) {
    throw InternalError(fmt::format("{}: cannot open the log: {}", out < 0 ? stdout_path : stderr_path,
                                    std::strerror(errno)));
  }
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) throw InternalError(fmt::format("{}: cannot start: {}", argv[0], std::strerror(errno)));
  if (pid == 0) {
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    if (nice > 0) {
      errno = 0;
      [[maybe_unused]] const int ignored = ::nice(nice);  // a failure (-1 with errno) only leaves the priority as it is
    }
    ::execv(args[0], args.data());
    const std::string message = fmt::format("cannot run {}: {}\n", argv[0], std::strerror(errno));
    [[maybe_unused]] const ssize_t ignored = ::write(2, message.data(), message.size());
    ::_exit(127);
  }
  ::close(in);
  ::close(out);
  ::close(err);
  int status = 0;
  struct rusage usage {};
  while (::wait4(pid, &status, 0, &usage) < 0) {
    if (errno != EINTR) throw InternalError(fmt::format("{}: wait failed: {}", argv[0], std::strerror(errno)));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return FromStatus(status, usage, seconds);
}

std::string RunIsolated(const std::function<std::string()>& work, std::string* error) {
  int result_pipe[2], error_pipe[2];
  if (::pipe2(result_pipe, O_CLOEXEC) != 0 || ::pipe2(error_pipe, O_CLOEXEC) != 0) {
    throw InternalError(fmt::format("cannot create a pipe: {}", std::strerror(errno)));
  }
  const pid_t pid = ::fork();
  if (pid < 0) throw InternalError(fmt::format("cannot fork: {}", std::strerror(errno)));
  auto write_all = [](int fd, const std::string& text) {
    std::size_t done = 0;
    while (done < text.size()) {
      const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
      if (n <= 0) break;
      done += std::size_t(n);
    }
  };
  if (pid == 0) {
    ::close(result_pipe[0]);
    ::close(error_pipe[0]);
    int code = 0;
    try {
      write_all(result_pipe[1], work());
    } catch (const std::exception& e) {
      write_all(error_pipe[1], e.what());
      code = 2;
    }
    ::_exit(code);
  }
  ::close(result_pipe[1]);
  ::close(error_pipe[1]);
  auto read_all = [](int fd) {
    std::string text;
    char buffer[4096];
    ssize_t n;
    while ((n = ::read(fd, buffer, sizeof buffer)) > 0 || (n < 0 && errno == EINTR)) {
      if (n > 0) text.append(buffer, std::size_t(n));
    }
    ::close(fd);
    return text;
  };
  // The child's error is short; its result is read first and may be long.
  std::string result = read_all(result_pipe[0]);
  std::string message = read_all(error_pipe[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(status)) {
    *error = fmt::format("the reader crashed (signal {}, {})", WTERMSIG(status), ::strsignal(WTERMSIG(status)));
    return "";
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    *error = message.empty() ? "the reader failed" : message;
    return "";
  }
  error->clear();
  return result;
}

std::string LastLine(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    const auto begin = line.find_first_not_of(" \t\r");
    if (begin == std::string::npos) continue;
    last = line.substr(begin, line.find_last_not_of(" \t\r") - begin + 1);
  }
  return last;
}

}  // namespace polescan::farm
