#pragma once
/// \file
/// The writing visitor: writes the keys that the visit functions of scenario.hpp
/// declare as block YAML, the form of resolved_yaml (loader.hpp; internal to
/// scenarios/).
///
/// One line per key, indented two spaces per section, list entries as "- " items
/// four spaces in; a section with nothing in it is written `key: {}`, an empty list
/// `key: []`, an entry with nothing in it `- {}`. Values:
///   number    format_number(x), the shortest text that reads back to the same
///             double, with `# SI-unit` as a comment (angular frequencies also in Hz)
///   integer, boolean, choice   as they are
///   text      double_quoted(x) (yaml_messages.hpp), which reads back as x
///   numbers   a flow list [a, b]; texts a flow list of plain words where they read
///             back unchanged, else double-quoted entries
///   matrix    a flow list of rows; nothing when not given
/// so that reading the output with the Reader gives back the same values.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"
#include "scenarios/units.hpp"

namespace pztsim::scenario::detail {

class Writer : public VisitorBase<Writer> {
 public:
  /// The visit functions may leave out a default that older files never wrote (a
  /// case's `type: step`, scenario.hpp WritesYaml).
  static constexpr bool kWritesYaml = true;
  std::string out;

  void number(std::string_view key, double& x, Unit unit, const Constraint&, std::string_view, Need = Need::optional);
  void optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint&, std::string_view);
  template <class Int>
  void integer(std::string_view key, Int& x, const Constraint&, std::string_view) {
    line(std::string(key) + ": " + std::to_string(x));
  }
  void boolean(std::string_view key, bool& x, std::string_view);
  void text(std::string_view key, std::string& x, Charset, std::string_view, Need = Need::optional);
  void choice(std::string_view key, std::string& x, const Choices&, std::string_view, Need = Need::optional);
  void numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint&, std::string_view);
  void texts(std::string_view key, std::vector<std::string>& x, Charset, std::string_view);
  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape, std::string_view, Need = Need::optional);

  template <class F>
  void section(std::string_view key, F&& body, std::string_view, Need = Need::optional) {
    const std::size_t before = out.size();
    const bool dash = dash_;
    line(std::string(key) + ":");
    const std::size_t header_end = out.size();
    indent_ += 2;
    enter(key);
    body();
    leave();
    indent_ -= 2;
    if (out.size() == header_end) {
      out.resize(before);
      dash_ = dash;
      line(std::string(key) + ": {}");
    }
  }

  template <class Item>
  void list(std::string_view key, std::vector<Item>& items, ListRule, std::string_view, Need = Need::optional) {
    if (items.empty()) {
      line(std::string(key) + ": []");
      return;
    }
    line(std::string(key) + ":");
    for (std::size_t i = 0; i < items.size(); ++i) {
      indent_ += 4;
      dash_ = true;
      enter(key, index_text(i));
      visit(*this, items[i]);
      leave();
      if (dash_) line("{}");
      indent_ -= 4;
    }
  }

 private:
  void line(const std::string& s);
  int indent_ = 0;
  bool dash_ = false;
};

/// The YAML of one key as the Writer writes it (write(w) writes it with w); an
/// empty list when it writes nothing (a matrix that is not given).
template <class F>
YAML::Node written(std::string_view key, F&& write) {
  Writer w;
  write(w);
  if (w.out.empty()) return YAML::Node(YAML::NodeType::Sequence);
  const YAML::Node doc = YAML::Load(w.out);
  return doc[std::string(key)];
}

}  // namespace pztsim::scenario::detail
