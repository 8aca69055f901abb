#include "scenarios/loader.hpp"

// The public entry of the scenario files. The work is done in four parts:
//   input_guard    checks of the text before and after YAML parsing
//   set_option     --set options on the YAML tree
//   yaml_reader    the tree read into a Scenario (every key checked)
//   yaml_writer    a Scenario written as resolved YAML
// with the messages' positions and text in yaml_messages.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <system_error>

#include "core/error.hpp"
#include "scenarios/input_guard.hpp"
#include "scenarios/preflight.hpp"
#include "scenarios/set_option.hpp"
#include "scenarios/study.hpp"
#include "scenarios/tune.hpp"
#include "scenarios/yaml_messages.hpp"
#include "scenarios/yaml_reader.hpp"
#include "scenarios/yaml_writer.hpp"

namespace pztsim::scenario {
namespace {

using detail::apply_options;
using detail::check_deferred;
using detail::Deferred;
using detail::Origins;
using detail::parse_document;
using detail::Reader;
using detail::Reporter;
using detail::schema_visits;
using detail::TreeWalker;
using detail::Writer;
using detail::yaml_error;

Scenario load_text(const std::string& text, const std::string& where, const std::vector<std::string>& set_options) {
  YAML::Node root = parse_document(text, where);
  Origins origins;
  const Reporter rep(where, origins);
  try {
    TreeWalker(rep).walk(root, "", 1);
    const auto declare = [](auto& v) {
      Scenario fresh;
      visit(v, fresh);
    };
    const std::vector<Deferred> deferred = apply_options(root, set_options, origins, rep, schema_visits(declare));
    Scenario s;
    Reader reader(rep, root);
    visit(reader, s);
    reader.finish();
    check_deferred(deferred);
    s.source_file = where;
    // What building the runs checks (the designs, the state sources, the loops) is
    // checked here too, so that a scenario that loads fails at run time only for a
    // numerical or physical reason (scenarios/preflight.hpp).
    try {
      check_buildable(s);
      // A study's paths, arguments and specs are checked before anything runs too.
      if (is_study(s)) (void)compile_study(s);
      // So is the tune section of the controller it names.
      if (!s.tune.controller.empty()) (void)compile_tune(s);
    } catch (const ConfigIssue& e) {
      reader.fail_at(e.key_path(), e.what());
    }
    return s;
  } catch (const YAML::Exception& e) {
    throw yaml_error(where, e);
  }
}

/// KeyVisitor calls of a test's `declare`, forwarded to the visitor v.
template <class V>
void declare_with(V& v, const std::function<void(KeyVisitor&)>& declare) {
  KeyVisitorFor<V> k(v);
  declare(k);
}

/// The file's text, checking that it can be opened, is not a directory and is not
/// larger than the limit before reading it.
std::string read_file(const std::string& path) {
  const auto error_text = [](int err) { return std::error_code(err, std::generic_category()).message(); };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw ScenarioError(path, std::nullopt, std::nullopt, "cannot open: " + error_text(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw ScenarioError(path, std::nullopt, std::nullopt, "cannot open: " + error_text(errno));
  if (S_ISDIR(st.st_mode)) throw ScenarioError(path, std::nullopt, std::nullopt, "cannot open: " + error_text(EISDIR));
  if (S_ISREG(st.st_mode)) detail::check_size(static_cast<std::size_t>(st.st_size), path, "the file");
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw ScenarioError(path, std::nullopt, std::nullopt, "cannot read: " + error_text(errno));
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    detail::check_size(text.size(), path, "the file");
  }
  return text;
}

}  // namespace

Scenario load_scenario(const std::string& path, const std::vector<std::string>& set_options) {
  return load_text(read_file(path), path, set_options);
}

Scenario load_scenario_text(const std::string& text, const std::string& name_for_messages,
                            const std::vector<std::string>& set_options) {
  return load_text(text, name_for_messages, set_options);
}

void read_keys(const std::string& text, const std::string& name_for_messages,
               const std::function<void(KeyVisitor&)>& declare, const std::vector<std::string>& set_options) {
  const std::string& where = name_for_messages;
  YAML::Node root = parse_document(text, where);
  Origins origins;
  const Reporter rep(where, origins);
  try {
    TreeWalker(rep).walk(root, "", 1);
    const auto each = [&](auto& v) { declare_with(v, declare); };
    const std::vector<Deferred> deferred = apply_options(root, set_options, origins, rep, schema_visits(each));
    Reader reader(rep, root);
    declare_with(reader, declare);
    reader.finish();
    check_deferred(deferred);
  } catch (const YAML::Exception& e) {
    throw yaml_error(where, e);
  }
}

std::string write_keys(const std::function<void(KeyVisitor&)>& declare) {
  Writer w;
  declare_with(w, declare);
  return w.out;
}

std::string resolved_yaml(const Scenario& s) {
  Scenario copy = s;
  Writer w;
  std::string source;
  for (char c : s.source_file) source += static_cast<unsigned char>(c) < 0x20 ? '?' : c;
  w.out =
      "# Resolved scenario: every key that applies, with defaults. Numbers are SI\n"
      "# (the unit is in the comment); it loads back to the same scenario.\n";
  if (!source.empty()) w.out += "# Source: " + source + "\n";
  visit(w, copy);
  return w.out;
}

}  // namespace pztsim::scenario
