#include "common/yaml_guard.h"

#include <fmt/format.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

#include "common/text.h"

namespace mcsweep {
namespace {

// Walks a file's parse events before any node graph is built. An alias names a node by its
// anchor, so a graph may share nodes or, where an alias sits inside the node it names, hold a
// cycle that every later walk would follow until the stack is gone. Refused here: an alias of a
// node still open (the cycle), and aliases that expand the file past max_nodes nodes (the
// "billion laughs": a few lines that expand to a tree no walk can finish).
class AliasGuard : public YAML::EventHandler {
 public:
  AliasGuard(const std::string& file, int64_t max_nodes) : file_(file), max_nodes_(max_nodes) {}

  // Ok, or the first cycle or over-expansion found.
  const Status& status() const { return status_; }

  void OnDocumentStart(const YAML::Mark&) override {
    open_.clear();
    sizes_.clear();
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override { Leaf(mark, anchor, ""); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string& value) override {
    Leaf(mark, anchor, value);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    if (!status_.ok()) return;
    for (const Open& o : open_) {
      if (o.anchor == anchor) {
        Fail(mark,
             "an alias inside the node it names (a cycle); an alias may only repeat a "
             "node that ends before it");
        return;
      }
    }
    const auto size = sizes_.find(anchor);
    Count(mark, size == sizes_.end() ? 1 : size->second);
    NextItem("");
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    Start(mark, anchor, false);
  }
  void OnSequenceEnd() override { End(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    Start(mark, anchor, true);
  }
  void OnMapEnd() override { End(); }

 private:
  struct Open {
    YAML::anchor_t anchor;
    int64_t nodes_before;  // nodes_ when this node began
    bool is_map;
    bool at_key;      // a map's next item is a key
    std::string key;  // a map's current key
  };

  void Leaf(const YAML::Mark& mark, YAML::anchor_t anchor, const std::string& value) {
    if (!status_.ok()) return;
    Count(mark, 1);
    if (anchor != YAML::NullAnchor) sizes_[anchor] = 1;
    NextItem(value);
  }
  void Start(const YAML::Mark& mark, YAML::anchor_t anchor, bool is_map) {
    if (!status_.ok()) return;
    Count(mark, 1);
    open_.push_back(Open{anchor, nodes_ - 1, is_map, true, ""});
  }
  void End() {
    if (!status_.ok() || open_.empty()) return;
    const Open done = open_.back();
    open_.pop_back();
    if (done.anchor != YAML::NullAnchor) sizes_[done.anchor] = nodes_ - done.nodes_before;
    NextItem("");
  }
  // A node ended inside the innermost open one: a map alternates between key and value.
  void NextItem(const std::string& scalar) {
    if (open_.empty() || !open_.back().is_map) return;
    Open& map = open_.back();
    if (map.at_key) map.key = scalar;
    map.at_key = !map.at_key;
  }
  void Count(const YAML::Mark& mark, int64_t nodes) {
    nodes_ += nodes;
    if (nodes_ > max_nodes_) {
      Fail(mark, fmt::format("aliases expand the file to over {} nodes", max_nodes_));
    }
  }
  void Fail(const YAML::Mark& mark, const std::string& what) {
    std::string key;
    for (const Open& o : open_) {
      if (o.is_map && !o.at_key && !o.key.empty()) key += (key.empty() ? "" : ".") + o.key;
    }
    status_ = Status::InvalidArgument(file_ + ":" + std::to_string(mark.line + 1) + ": " +
                                      (key.empty() ? "" : key + ": ") + what);
  }

  const std::string& file_;
  const int64_t max_nodes_;
  std::vector<Open> open_;
  std::map<YAML::anchor_t, int64_t> sizes_;  // an anchored node's size, once it has ended
  int64_t nodes_ = 0;
  Status status_ = Status::Ok();
};

}  // namespace

// Text a YAML parser reads as we do: UTF-8 (RFC 3629: no overlong forms, no surrogates, nothing
// past U+10FFFF) without NUL bytes. A UTF-16 file or a stray Latin-1 byte, even in a comment,
// is named with its line.
Status CheckUtf8(const std::string& text, const std::string& file) {
  const std::optional<size_t> bad = FirstNonUtf8(text);
  if (!bad) return Status::Ok();
  const auto line =
      1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(*bad), '\n');
  return Status::InvalidArgument(
      fmt::format("{}:{}: byte 0x{:02x} is not UTF-8 text; save the file as UTF-8", file, line,
                  static_cast<unsigned char>(text[*bad])));
}

Status CheckAliases(const std::string& text, const std::string& file, int64_t max_nodes) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  AliasGuard guard(file, max_nodes);
  while (guard.status().ok() && parser.HandleNextDocument(guard)) {
  }
  return guard.status();
}

}  // namespace mcsweep
