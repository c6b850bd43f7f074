// Reading the shell's lines: readline on a terminal (history in ~/.sotvsa_history, Tab
// completion), plain lines otherwise.
//
// Ctrl-C at the prompt clears the half-typed line and gives a fresh prompt, as bash and
// python do; it never ends the shell. readline's callback interface waits in pselect()
// with SIGINT unblocked only there, so the handler only sets a flag and the line is
// cleared outside it (readline is not async-signal-safe).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace sotvsa {

class LineReader {
public:
  using Completer = std::function<std::vector<std::string>(const std::string& line_so_far, const std::string& word)>;
  enum class Status { Line, Interrupted, End };

  explicit LineReader(Completer completer);
  ~LineReader();
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  bool terminal() const { return terminal_; }
  Status read(const char* prompt, std::string& line);
  // Keep a chunk the user ran in the history (the file too, when it can be written).
  void remember(const std::string& chunk);

private:
  Status read_terminal(const char* prompt, std::string& line);
  void open_history();
  void warn_history(const std::string& why);
  bool terminal_;
  std::string history_path_;  // "" when the history is not kept in a file
};

}  // namespace sotvsa
