// Errors with context. Every error graspflow reports names where it happened: a file, a JSON pointer,
// a node id, a frame timestamp. Diagnostics are collected (validation reports all of them at once);
// exceptions carry one message that already holds the context.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gf {

// One problem found in a file: where (file, JSON pointer, node id) and what, with the valid choices.
struct Diagnostic {
  std::string file;     // may be empty for graphs built in code
  std::string pointer;  // JSON pointer into the file, e.g. "/nodes/2/in/mask"
  std::string node;     // node id, empty when the problem is not inside a node
  std::string message;  // what is wrong and, where it helps, what would be right

  // "graph.json:/nodes/2/in/mask: [node blobs] unknown input port `mak`; did you mean `mask`?"
  std::string str() const;
};

std::string format(const std::vector<Diagnostic>& diagnostics);

// Thrown when a graph or file fails validation; holds every diagnostic found.
class ValidationError : public std::runtime_error {
 public:
  explicit ValidationError(std::vector<Diagnostic> diagnostics);
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

// Thrown by the plugin loader: the message says which file, which folders and why.
class PluginError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A stage failed while processing a frame. Carries node id, stage name and the frame timestamp.
class StageError : public std::runtime_error {
 public:
  StageError(std::string node, std::string stage, int64_t timestamp_ns, const std::string& what);
  const std::string& node() const { return node_; }
  const std::string& stage() const { return stage_; }
  int64_t timestamp_ns() const { return timestamp_ns_; }

 private:
  std::string node_, stage_;
  int64_t timestamp_ns_;
};

// The closest candidate to `word` by edit distance, if it is close enough to be a likely typo.
std::optional<std::string> closest(const std::string& word, const std::vector<std::string>& candidates);

// "did you mean `mask`? ports of blob_detect: mask" (or just the list when nothing is close).
std::string suggest(const std::string& word, const std::vector<std::string>& candidates,
                    const std::string& what);

}  // namespace gf
