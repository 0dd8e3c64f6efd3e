#include "entrap/params.hpp"

#include "internal/param_front.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "internal/format.hpp"

namespace entrap {

namespace {

std::string format_error(const std::string& file, int line, int column, const std::string& path, const std::string& message) {
  std::ostringstream os;
  os << file;
  if (line > 0) os << ':' << line << ':' << column;
  os << ": ";
  if (!path.empty()) os << path << ": ";
  os << message;
  return os.str();
}

// A quoted scalar ("12", '12') is text, whatever it spells.
bool quoted(const YAML::Node& n) { return n.IsScalar() && n.Tag() == "!"; }

std::string shown(const YAML::Node& n) {
  if (quoted(n)) return "the text '" + printable(n.Scalar()) + "' (a quoted value is text)";
  if (n.IsScalar()) return "'" + printable(n.Scalar()) + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  return "nothing";
}

size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string join(const std::vector<std::string>& words) {
  std::string s;
  for (const auto& w : words) s += (s.empty() ? "" : ", ") + w;
  return s;
}

}  // namespace

std::string printable(const std::string& text) {
  std::string out;
  for (const unsigned char c : text) {
    if (out.size() >= 40) {
      out += "...";
      break;
    }
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  return out;
}

KeyAssignment parse_key_assignment(const std::string& option, const std::string& spec, const std::string& form,
                                   const std::string& example) {
  const size_t eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError(option + " " + spec, 0, 0, "", "expected key.path=" + form + " (for example " + example + ")");
  KeyAssignment a;
  a.path = spec.substr(0, eq);
  a.value = spec.substr(eq + 1);
  size_t from = 0;
  for (;;) {
    const size_t dot = a.path.find('.', from);
    const std::string k = a.path.substr(from, dot == std::string::npos ? std::string::npos : dot - from);
    if (k.empty()) throw ScenarioError(option + " " + a.path, 0, 0, a.path, "empty key in the path");
    a.keys.push_back(k);
    if (dot == std::string::npos) break;
    from = dot + 1;
  }
  return a;
}

ScenarioError::ScenarioError(std::string file, int line, int column, std::string path, std::string message)
    : std::runtime_error(format_error(file, line, column, path, message)),
      file_(std::move(file)),
      line_(line),
      column_(column),
      path_(std::move(path)),
      message_(std::move(message)) {}

bool Range::contains(double v) const {
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::describe() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    return std::string("in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) + (hi_open ? ")" : "]");
  if (has_lo) return std::string(lo_open ? "> " : ">= ") + format_number(lo);
  if (has_hi) return std::string(hi_open ? "< " : "<= ") + format_number(hi);
  return "a finite number";
}

void check_quotes(const std::string& text, const std::string& file) {
  // yaml-cpp accepts a quote that is never closed and takes the lines after
  // it into the value ("name: \"abc" then "steps: 10" runs 1000 steps). A
  // quoted value here must end on the line it starts.
  const size_t n = text.size();
  int line = 1;
  int block_indent = -1;  // inside a block scalar (| or >): lines indented more are its text
  for (size_t i = 0; i < n; ++line) {
    size_t e = text.find('\n', i);
    if (e == std::string::npos) e = n;
    size_t k = i;
    while (k < e && (text[k] == ' ' || text[k] == '\t')) ++k;
    const int indent = static_cast<int>(k - i);
    const bool blank = k == e || text[k] == '\r';
    if (block_indent >= 0 && (blank || indent > block_indent)) {
      i = e + 1;
      continue;
    }
    block_indent = -1;
    bool token_start = true;  // where a value or key may begin
    for (size_t c = k; c < e; ++c) {
      const char ch = text[c];
      if (ch == '#' && (c == k || text[c - 1] == ' ' || text[c - 1] == '\t')) break;
      if (ch == ' ' || ch == '\t' || ch == '\r') continue;
      if ((ch == '"' || ch == '\'') && token_start) {
        size_t d = c + 1;
        bool closed = false;
        while (d < e) {
          if (ch == '"' && text[d] == '\\') {
            d += 2;
            continue;
          }
          if (text[d] == ch) {
            if (ch == '\'' && d + 1 < e && text[d + 1] == '\'') {
              d += 2;
              continue;
            }
            closed = true;
            break;
          }
          ++d;
        }
        if (!closed)
          throw ScenarioError(file, line, static_cast<int>(c - i) + 1, "",
                              std::string("the quoted value opened here does not end on this line (a closing ") + ch +
                                  " is missing?); a quoted value must end on the line it starts");
        c = d;
        token_start = false;
        continue;
      }
      if ((ch == '|' || ch == '>') && token_start) {
        size_t d = c + 1;
        while (d < e && (std::isdigit(static_cast<unsigned char>(text[d])) || text[d] == '+' || text[d] == '-')) ++d;
        while (d < e && (text[d] == ' ' || text[d] == '\t' || text[d] == '\r')) ++d;
        if (d == e || text[d] == '#') {
          block_indent = indent;
          break;
        }
      }
      const bool next_blank = c + 1 >= e || text[c + 1] == ' ' || text[c + 1] == '\t' || text[c + 1] == '\r';
      token_start = ch == '[' || ch == '{' || ch == ',' || ((ch == ':' || ch == '-' || ch == '?') && next_blank);
    }
    i = e + 1;
  }
}

YAML::Node parse_yaml(const std::string& text, const std::string& file) {
  check_quotes(text, file);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(file, e.mark.line + 1, e.mark.column + 1, "", "YAML syntax error: " + e.msg);
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  return root;
}

std::string closest_word(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_d = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& c : candidates) {
    const size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

struct ParamReader::Impl {
  Impl(YAML::Node node, std::string path, std::shared_ptr<SourceInfo> source, Json* out);
  double number(std::string_view key, double def, Range range);
  double number(std::string_view key, Range range);
  std::int64_t integer(std::string_view key, std::int64_t def, std::int64_t lo, std::int64_t hi);
  bool boolean(std::string_view key, bool def);
  std::string text(std::string_view key, std::string def);
  std::string choice(std::string_view key, std::string def, const std::vector<std::string>& allowed);
  Vec2 point(std::string_view key);
  std::vector<Vec2> points(std::string_view key);
  std::vector<double> numbers(std::string_view key, Range range);
  std::vector<std::string> words(std::string_view key, const std::vector<std::string>& allowed);
  bool has(std::string_view key);
  ParamReader child(std::string_view key);
  std::vector<ParamReader> children(std::string_view key);
  void finish();
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;
  std::string path_of(std::string_view key) const;
  YAML::Node value(std::string_view key);
  [[noreturn]] void fail_at(const YAML::Node& at, std::string_view key, const std::string& message) const;
  double as_number(const YAML::Node& n, std::string_view key, Range range) const;
  // Notes where the value at `path` is in the file (SpecSource::marks).
  void remember(const YAML::Node& n, const std::string& path);

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<SourceInfo> source_;
  Json* out_;
  std::set<std::string> known_;
};

ParamReader yaml_reader(YAML::Node node, std::string path, std::shared_ptr<SourceInfo> source, Json* out) {
  return ParamReader(std::make_unique<ParamReader::Impl>(std::move(node), std::move(path), std::move(source), out));
}

ParamReader::ParamReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ParamReader::~ParamReader() = default;
ParamReader::ParamReader(ParamReader&&) noexcept = default;
ParamReader& ParamReader::operator=(ParamReader&&) noexcept = default;

double ParamReader::number(std::string_view key, double def, Range range) { return impl_->number(key, def, range); }
double ParamReader::number(std::string_view key, Range range) { return impl_->number(key, range); }
std::int64_t ParamReader::integer(std::string_view key, std::int64_t def, std::int64_t lo, std::int64_t hi) {
  return impl_->integer(key, def, lo, hi);
}
bool ParamReader::boolean(std::string_view key, bool def) { return impl_->boolean(key, def); }
std::string ParamReader::text(std::string_view key, std::string def) { return impl_->text(key, std::move(def)); }
std::string ParamReader::choice(std::string_view key, std::string def, const std::vector<std::string>& allowed) {
  return impl_->choice(key, std::move(def), allowed);
}
Vec2 ParamReader::point(std::string_view key) { return impl_->point(key); }
std::vector<Vec2> ParamReader::points(std::string_view key) { return impl_->points(key); }
std::vector<double> ParamReader::numbers(std::string_view key, Range range) { return impl_->numbers(key, range); }
std::vector<std::string> ParamReader::words(std::string_view key, const std::vector<std::string>& allowed) {
  return impl_->words(key, allowed);
}
bool ParamReader::has(std::string_view key) { return impl_->has(key); }
ParamReader ParamReader::child(std::string_view key) { return impl_->child(key); }
std::vector<ParamReader> ParamReader::children(std::string_view key) { return impl_->children(key); }
void ParamReader::allow(std::string_view key) { impl_->known_.insert(std::string(key)); }
void ParamReader::finish() { impl_->finish(); }
void ParamReader::fail(std::string_view key, const std::string& message) const { impl_->fail(key, message); }
std::string ParamReader::path_of(std::string_view key) const { return impl_->path_of(key); }

ParamReader::Impl::Impl(YAML::Node node, std::string path, std::shared_ptr<SourceInfo> source, Json* out)
    : node_(std::move(node)), path_(std::move(path)), source_(std::move(source)), out_(out) {
  if (out_ && !out_->is_object()) *out_ = Json::object();
  if (node_ && !node_.IsNull() && !node_.IsMap()) fail_at(node_, "", "expected a map of keys, got " + shown(node_));
  // A key given twice: YAML would keep one of the two silently.
  if (node_ && node_.IsMap()) {
    std::map<std::string, int> first;  // key -> its line
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      if (!it->first.IsScalar()) continue;
      const std::string k = it->first.Scalar();
      const int line = it->first.Mark().is_null() ? 0 : it->first.Mark().line + 1;
      if (const auto seen = first.find(k); seen != first.end())
        fail_at(it->first, printable(k), "the key is given twice (first at line " + std::to_string(seen->second) + "); give it once");
      first.emplace(k, line);
    }
  }
}

std::string ParamReader::Impl::path_of(std::string_view key) const {
  if (key.empty()) return path_;
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

void ParamReader::Impl::fail_at(const YAML::Node& at, std::string_view key, const std::string& message) const {
  const std::string path = path_of(key);
  // A value given with --set has no place in the file: name the option instead.
  if (source_->overrides(path)) throw ScenarioError("--set", 0, 0, path, message);
  int line = 0, column = 0;
  if (at) {
    const YAML::Mark m = at.Mark();
    if (!m.is_null()) {
      line = m.line + 1;
      column = m.column + 1;
    }
  }
  throw ScenarioError(source_->file_of(path), line, column, path, message);
}

void ParamReader::Impl::fail(std::string_view key, const std::string& message) const {
  YAML::Node at = node_;
  if (!key.empty() && node_ && node_.IsMap() && node_[std::string(key)]) at = node_[std::string(key)];
  fail_at(at, key, message);
}

YAML::Node ParamReader::Impl::value(std::string_view key) {
  known_.insert(std::string(key));
  if (!node_ || !node_.IsMap()) return YAML::Node();
  // A const lookup does not insert the key into the map.
  const YAML::Node& cnode = node_;
  YAML::Node v = cnode[std::string(key)];
  remember(v, path_of(key));
  return v;
}

void ParamReader::Impl::remember(const YAML::Node& n, const std::string& path) {
  if (!n.IsDefined() || n.IsNull()) return;
  const YAML::Mark m = n.Mark();
  if (!m.is_null()) source_->marks.emplace(path, std::make_pair(m.line + 1, m.column + 1));
}

bool ParamReader::Impl::has(std::string_view key) {
  const YAML::Node v = value(key);
  return v.IsDefined() && !v.IsNull();
}

double ParamReader::Impl::as_number(const YAML::Node& n, std::string_view key, Range range) const {
  // "a number >= 0", or "a finite number" when any number will do.
  const bool any = !std::isfinite(range.lo) && !std::isfinite(range.hi);
  const std::string wanted = any ? range.describe() : "a number " + range.describe();
  if (!n.IsScalar() || quoted(n)) fail_at(n, key, "expected " + wanted + ", got " + shown(n));
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail_at(n, key, "expected " + wanted + ", got " + shown(n));
  }
  if (!std::isfinite(v))
    fail_at(n, key, "must be a finite number" + (any ? std::string() : " " + range.describe()) + ", got " + printable(n.Scalar()));
  if (!range.contains(v)) fail_at(n, key, "must be " + range.describe() + ", got " + printable(n.Scalar()));
  return v;
}

double ParamReader::Impl::number(std::string_view key, double def, Range range) {
  const YAML::Node n = value(key);
  const double v = (n.IsDefined() && !n.IsNull()) ? as_number(n, key, range) : def;
  if (out_) (*out_)[std::string(key)] = v;
  return v;
}

double ParamReader::Impl::number(std::string_view key, Range range) {
  const YAML::Node n = value(key);
  if (!n.IsDefined() || n.IsNull()) fail_at(node_, key, "is required: a number " + range.describe());
  const double v = as_number(n, key, range);
  if (out_) (*out_)[std::string(key)] = v;
  return v;
}

std::int64_t ParamReader::Impl::integer(std::string_view key, std::int64_t def, std::int64_t lo, std::int64_t hi) {
  const YAML::Node n = value(key);
  std::int64_t v = def;
  const std::string allowed = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (n.IsDefined() && !n.IsNull()) {
    if (!n.IsScalar() || quoted(n)) fail_at(n, key, "expected " + allowed + ", got " + shown(n));
    try {
      v = n.as<std::int64_t>();
    } catch (const YAML::Exception&) {
      fail_at(n, key, "expected " + allowed + ", got " + shown(n));
    }
    if (v < lo || v > hi) fail_at(n, key, "must be " + allowed + ", got " + n.Scalar());
  }
  if (out_) (*out_)[std::string(key)] = v;
  return v;
}

bool ParamReader::Impl::boolean(std::string_view key, bool def) {
  const YAML::Node n = value(key);
  bool v = def;
  if (n.IsDefined() && !n.IsNull()) {
    try {
      if (!n.IsScalar() || quoted(n)) throw YAML::Exception(YAML::Mark(), "");
      v = n.as<bool>();
    } catch (const YAML::Exception&) {
      fail_at(n, key, "expected true or false, got " + shown(n));
    }
  }
  if (out_) (*out_)[std::string(key)] = v;
  return v;
}

std::string ParamReader::Impl::text(std::string_view key, std::string def) {
  const YAML::Node n = value(key);
  std::string v = std::move(def);
  if (n.IsDefined() && !n.IsNull()) {
    if (!n.IsScalar()) fail_at(n, key, "expected a text, got " + shown(n));
    v = n.Scalar();
  }
  if (out_) (*out_)[std::string(key)] = v;
  return v;
}

std::string ParamReader::Impl::choice(std::string_view key, std::string def, const std::vector<std::string>& allowed) {
  const YAML::Node n = value(key);
  std::string v = std::move(def);
  if (n.IsDefined() && !n.IsNull()) {
    if (!n.IsScalar()) fail_at(n, key, "expected one of " + join(allowed) + ", got " + shown(n));
    v = n.Scalar();
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      const std::string near = closest_word(v, allowed);
      fail_at(n, key,
              "unknown value '" + v + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") + " (allowed: " + join(allowed) + ")");
    }
  }
  if (out_) (*out_)[std::string(key)] = v;
  return v;
}

Vec2 ParamReader::Impl::point(std::string_view key) {
  const YAML::Node n = value(key);
  if (!n.IsDefined() || n.IsNull()) fail_at(node_, key, "is required: a point [x, y] in metres");
  if (!n.IsSequence() || n.size() != 2) fail_at(n, key, "expected a point [x, y] in metres, got " + shown(n));
  const Vec2 p{as_number(n[0], key, Range::any()), as_number(n[1], key, Range::any())};
  if (out_) (*out_)[std::string(key)] = {p.x, p.y};
  return p;
}

std::vector<Vec2> ParamReader::Impl::points(std::string_view key) {
  const YAML::Node n = value(key);
  std::vector<Vec2> ps;
  if (!n.IsDefined() || n.IsNull()) return ps;
  if (!n.IsSequence()) fail_at(n, key, "expected a list of points [[x, y], ...], got " + shown(n));
  Json arr = Json::array();
  for (size_t i = 0; i < n.size(); ++i) {
    const YAML::Node q = n[i];
    const std::string item = std::string(key) + "[" + std::to_string(i) + "]";
    remember(q, path_of(item));
    if (!q.IsSequence() || q.size() != 2) fail_at(q, item, "expected a point [x, y] in metres, got " + shown(q));
    ps.push_back({as_number(q[0], item, Range::any()), as_number(q[1], item, Range::any())});
    arr.push_back({ps.back().x, ps.back().y});
  }
  if (out_) (*out_)[std::string(key)] = arr;
  return ps;
}

std::vector<double> ParamReader::Impl::numbers(std::string_view key, Range range) {
  const YAML::Node n = value(key);
  std::vector<double> vs;
  if (!n.IsDefined() || n.IsNull()) return vs;
  if (!n.IsSequence()) fail_at(n, key, "expected a list of numbers, got " + shown(n));
  for (size_t i = 0; i < n.size(); ++i) vs.push_back(as_number(n[i], std::string(key) + "[" + std::to_string(i) + "]", range));
  if (out_) (*out_)[std::string(key)] = vs;
  return vs;
}

std::vector<std::string> ParamReader::Impl::words(std::string_view key, const std::vector<std::string>& allowed) {
  const YAML::Node n = value(key);
  std::vector<std::string> ws;
  if (!n.IsDefined() || n.IsNull()) return ws;
  if (!n.IsSequence()) fail_at(n, key, "expected a list of " + join(allowed) + ", got " + shown(n));
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string at = std::string(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsScalar()) fail_at(n[i], at, "expected one of " + join(allowed) + ", got " + shown(n[i]));
    const std::string v = n[i].Scalar();
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      const std::string near = closest_word(v, allowed);
      fail_at(n[i], at,
              "unknown value '" + v + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") + " (allowed: " + join(allowed) + ")");
    }
    ws.push_back(v);
  }
  if (out_) (*out_)[std::string(key)] = ws;
  return ws;
}

ParamReader ParamReader::Impl::child(std::string_view key) {
  const YAML::Node n = value(key);
  Json* sub = out_ ? &(*out_)[std::string(key)] : nullptr;
  if (n.IsDefined() && !n.IsNull() && !n.IsMap()) fail_at(n, key, "expected a map of keys, got " + shown(n));
  return yaml_reader(n.IsDefined() ? n : YAML::Node(), path_of(key), source_, sub);
}

std::vector<ParamReader> ParamReader::Impl::children(std::string_view key) {
  const YAML::Node n = value(key);
  std::vector<ParamReader> items;
  if (!n.IsDefined() || n.IsNull()) return items;
  if (!n.IsSequence()) fail_at(n, key, "expected a list, got " + shown(n));
  Json* arr = nullptr;
  if (out_) {
    (*out_)[std::string(key)] = Json::array();
    arr = &(*out_)[std::string(key)];
    for (size_t i = 0; i < n.size(); ++i) arr->push_back(Json::object());
  }
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string item = path_of(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsMap()) {
      const Impl self(YAML::Node(), path_, source_, nullptr);
      self.fail_at(n[i], std::string(key) + "[" + std::to_string(i) + "]", "expected a map of keys, got " + shown(n[i]));
    }
    remember(n[i], item);
    items.push_back(yaml_reader(n[i], item, source_, arr ? &(*arr)[i] : nullptr));
  }
  return items;
}

void ParamReader::Impl::finish() {
  if (!node_ || !node_.IsMap()) return;
  std::vector<std::string> allowed(known_.begin(), known_.end());
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string k = it->first.Scalar();
    if (known_.count(k)) continue;
    const std::string near = closest_word(k, allowed);
    fail_at(it->first, k,
            "unknown key" + (near.empty() ? std::string() : "; did you mean '" + near + "'?") + " (allowed here: " + join(allowed) + ")");
  }
}

}  // namespace entrap
