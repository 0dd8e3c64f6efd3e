#include "util.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "entrap/controller.hpp"
#include "entrap/params.hpp"
#include "entrap/run_folder.hpp"

namespace entrap::app {

namespace fs = std::filesystem;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string part; std::getline(ss, part, sep);)
    if (!part.empty()) out.push_back(part);
  return out;
}

void check_controller(const std::string& name, const std::string& option) {
  if (find_controller(name)) return;
  std::vector<std::string> all;
  for (const auto& e : controller_registry()) all.push_back(e.name);
  const std::string near = closest_word(name, all);
  throw ScenarioError(
      option, 0, 0, "",
      "unknown controller '" + name + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") + " (see `entrap list`)");
}

std::vector<std::string> controller_sets(const std::vector<std::string>& sets, const std::string& controller) {
  std::vector<std::string> out;
  for (const auto& s : sets) {
    const size_t colon = s.find(':'), eq = s.find('=');
    if (colon == std::string::npos || colon > eq)
      out.push_back(s);
    else if (s.substr(0, colon) == controller)
      out.push_back(s.substr(colon + 1));
  }
  return out;
}

std::string csv_number(double v) {
  std::string s;
  append_number(s, v);
  return s;
}

void write_file(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

std::vector<std::vector<std::string>> read_rows(const fs::path& path, std::string& header) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  if (!std::getline(in, header)) return rows;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // no newline after it: cut by a kill
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(std::move(cells));
  }
  return rows;
}

void new_output_folder(const fs::path& dir, const std::string& resume_command) {
  if (fs::exists(dir) && !fs::is_empty(dir))
    throw ScenarioError(
        dir.string(), 0, 0, "",
        "exists and is not empty; `" + resume_command + " " + dir.string() + "` continues the work there, or choose another --out");
  fs::create_directories(dir);
}

}  // namespace entrap::app
