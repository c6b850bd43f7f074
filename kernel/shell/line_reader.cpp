#include "line_reader.hpp"

#include <readline/history.h>
#include <readline/readline.h>
#include <fcntl.h>
#include <sys/select.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <iostream>

namespace sotvsa {

namespace {

// One shell per process reads from the terminal: readline's callbacks are plain functions.
LineReader::Completer* active_completer = nullptr;
volatile std::sig_atomic_t prompt_interrupted = 0;
bool line_done = false;
bool line_end = false;
std::string line_read;

void on_prompt_interrupt(int) { prompt_interrupted = 1; }

void on_line(char* raw) {
  line_done = true;
  line_end = raw == nullptr;
  if (raw) line_read = raw;
  std::free(raw);
  rl_callback_handler_remove();  // no prompt again until the next read
}

char* completion_generator(const char* text, int state) {
  static std::vector<std::string> matches;
  static std::size_t next = 0;
  if (state == 0) {
    const std::string line_so_far(rl_line_buffer, static_cast<std::size_t>(std::max(0, rl_point)));
    matches = active_completer && *active_completer ? (*active_completer)(line_so_far, text) : std::vector<std::string>{};
    next = 0;
  }
  if (next >= matches.size()) return nullptr;
  return strdup(matches[next++].c_str());
}

char** attempted_completion(const char* text, int, int) {
  rl_attempted_completion_over = 1;  // no file-name fallback
  return rl_completion_matches(text, completion_generator);
}

}  // namespace

LineReader::LineReader(Completer completer) : terminal_(isatty(STDIN_FILENO)) {
  if (!terminal_) return;
  active_completer = new Completer(std::move(completer));
  rl_catch_signals = 0;  // SIGINT is ours: readline's handler would re-raise it
  rl_attempted_completion_function = attempted_completion;
  rl_completer_word_break_characters = const_cast<char*>(" \t\n\"'`@$><=;|&{(,+-*/%^#~[]");
  open_history();
}

LineReader::~LineReader() {
  if (!terminal_) return;
  delete active_completer;
  active_completer = nullptr;
}

void LineReader::warn_history(const std::string& why) {
  std::fprintf(stderr, "sotvsa: %s: this session's history is not saved\n", why.c_str());
  std::fflush(stderr);
  history_path_.clear();
}

// The file is created when missing (readline's append_history only appends to an
// existing one); a home that cannot hold it is a warning, the shell works without.
void LineReader::open_history() {
  const char* home = std::getenv("HOME");
  if (!home || !*home) return warn_history("HOME is not set");
  history_path_ = std::string(home) + "/.sotvsa_history";
  const int fd = ::open(history_path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0600);
  if (fd < 0) return warn_history("cannot write " + history_path_ + " (" + std::strerror(errno) + ")");
  ::close(fd);
  read_history(history_path_.c_str());
}

void LineReader::remember(const std::string& chunk) {
  if (!terminal_) return;
  add_history(chunk.c_str());
  if (history_path_.empty()) return;
  if (const int err = append_history(1, history_path_.c_str()); err != 0)
    warn_history("cannot write " + history_path_ + " (" + std::strerror(err) + ")");
}

LineReader::Status LineReader::read(const char* prompt, std::string& line) {
  if (terminal_) return read_terminal(prompt, line);
  return std::getline(std::cin, line) ? Status::Line : Status::End;
}

LineReader::Status LineReader::read_terminal(const char* prompt, std::string& line) {
  // SIGINT is blocked except inside pselect: a Ctrl-C is seen there, never in the middle
  // of readline's own work.
  struct sigaction on_int{}, previous{};
  on_int.sa_handler = on_prompt_interrupt;
  sigemptyset(&on_int.sa_mask);
  sigaction(SIGINT, &on_int, &previous);
  sigset_t block, original;
  sigemptyset(&block);
  sigaddset(&block, SIGINT);
  sigprocmask(SIG_BLOCK, &block, &original);
  sigset_t wait_mask = original;
  sigdelset(&wait_mask, SIGINT);
  prompt_interrupted = 0;
  line_done = line_end = false;
  line_read.clear();
  rl_callback_handler_install(prompt, on_line);
  Status status = Status::End;
  for (;;) {
    fd_set in;
    FD_ZERO(&in);
    FD_SET(STDIN_FILENO, &in);
    const int ready = pselect(STDIN_FILENO + 1, &in, nullptr, nullptr, nullptr, &wait_mask);
    if (prompt_interrupted) {
      // Drop the half-typed line, as bash does: it is not glued to the next one.
      rl_free_line_state();
      rl_callback_sigcleanup();
      rl_replace_line("", 0);
      rl_point = rl_end = 0;
      rl_callback_handler_remove();
      std::fputs("^C\n", stdout);
      std::fflush(stdout);
      status = Status::Interrupted;
      break;
    }
    if (ready < 0) {
      if (errno == EINTR) continue;
      rl_callback_handler_remove();
      break;
    }
    rl_callback_read_char();
    if (line_done) {
      status = line_end ? Status::End : Status::Line;
      line = line_read;
      break;
    }
  }
  sigprocmask(SIG_SETMASK, &original, nullptr);
  sigaction(SIGINT, &previous, nullptr);
  return status;
}

}  // namespace sotvsa
