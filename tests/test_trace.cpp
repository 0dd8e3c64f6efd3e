#include "entrap/run_folder.hpp"

#include <gtest/gtest.h>
#include <charconv>
#include <filesystem>
#include <fstream>

#include <sstream>
#include "helpers.hpp"
#include "internal/format.hpp"

using namespace entrap;
namespace fs = std::filesystem;

TEST(Numbers, ShortestRoundTrip) {
  for (const double v : {0.0, -0.0, 1.0, 0.1, 1.0 / 3.0, 123456.789, 1e-300, -2.5e17, 4.000000000000001}) {
    std::string s;
    append_number(s, v);
    double back = 0;
    std::from_chars(s.data(), s.data() + s.size(), back);
    EXPECT_EQ(back, v) << s;
  }
  std::string s;
  append_number(s, 0.1);
  EXPECT_EQ(s, "0.1");
}

TEST(TraceWriter, HandBuiltState) {
  State s;
  s.step = 7;
  s.x = {1.5, 2};
  s.y = {0.25, 3};
  s.vx = {0, -1};
  s.vy = {0.5, 0};
  s.target = {1, -1};
  s.id = {0, 1};
  s.slot = {0, 1};
  TargetState t;
  t.position = {10, 20};
  t.velocity = {1.8, 0};
  s.targets = {t};
  std::ostringstream out;
  TraceWriter w(out);
  w.write(s);
  EXPECT_EQ(out.str(),
            "step,kind,id,x,y,vx,vy,target\n"
            "7,agent,0,1.5,0.25,0,0.5,1\n"
            "7,agent,1,2,3,-1,0,-1\n"
            "7,target,0,10,20,1.8,0,\n");
}

TEST(TraceWriter, RowsInIdOrderWhateverTheSlots) {
  State s;
  s.x = {2, 1};
  s.y = {0, 0};
  s.vx = {0, 0};
  s.vy = {0, 0};
  s.target = {-1, 0};
  s.id = {1, 0};  // slot 0 holds agent 1
  s.slot = {1, 0};
  std::ostringstream out;
  TraceWriter w(out);
  w.write(s);
  EXPECT_EQ(out.str(), "step,kind,id,x,y,vx,vy,target\n0,agent,0,1,0,0,0,0\n0,agent,1,2,0,0,0,-1\n");
}

namespace {
fs::path scratch(const std::string& name) { return test::scratch("entrap_trace_", name, false); }
}  // namespace

TEST(RunFolder, NothingWithoutCommit) {
  const fs::path dir = scratch("nocommit");
  {
    RunFolder f(dir);
    std::ofstream(f.file("trace.csv")) << "half";
  }
  EXPECT_FALSE(fs::exists(dir));
  for (const auto& e : fs::directory_iterator(dir.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".entrap_trace_nocommit.tmp"), std::string::npos);
}

TEST(RunFolder, CommitReplacesAnEarlierRun) {
  const fs::path dir = scratch("commit");
  for (const char* content : {"first", "second"}) {
    RunFolder f(dir);
    write_json(f.file("run.json"), Json{{"v", content}});
    f.commit();
  }
  std::ifstream in(dir / "run.json");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("second"), std::string::npos);
}

TEST(RunFolder, RefusesToReplaceOtherFolders) {
  const fs::path dir = scratch("other");
  fs::create_directories(dir);
  std::ofstream(dir / "precious.txt") << "keep";
  EXPECT_THROW(RunFolder f(dir), std::runtime_error);
  EXPECT_TRUE(fs::exists(dir / "precious.txt"));
}
