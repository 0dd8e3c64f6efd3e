// The cores this process may use: its CPU affinity mask, and its cgroup's
// CPU quota (containers, Slurm), not the machine's count.
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "entrap/simulation.hpp"

namespace entrap {

namespace {

// The CPU quota of cgroup v2 folder `dir` and its ancestors, in cores (the
// smallest; 0 when none is set).
double cgroup2_quota(std::string dir) {
  double best = 0.0;
  for (;;) {
    std::ifstream in("/sys/fs/cgroup" + dir + "/cpu.max");
    std::string quota;
    double period = 0.0;
    if (in >> quota >> period && quota != "max" && period > 0.0) {
      const double cores = std::atof(quota.c_str()) / period;
      if (cores > 0.0 && (best == 0.0 || cores < best)) best = cores;
    }
    if (dir.empty() || dir == "/") break;
    const size_t slash = dir.rfind('/');
    dir = slash == 0 || slash == std::string::npos ? "" : dir.substr(0, slash);
  }
  return best;
}

// The quota of the process's cgroup, v2 or v1 (0 when none).
double cgroup_quota() {
  std::ifstream in("/proc/self/cgroup");
  for (std::string line; std::getline(in, line);) {
    // "0::/path" (v2) or "N:cpu,cpuacct:/path" (v1).
    const size_t a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
    if (controllers.empty()) {
      if (const double q = cgroup2_quota(path == "/" ? "" : path); q > 0.0) return q;
    } else if (("," + controllers + ",").find(",cpu,") != std::string::npos) {
      for (const std::string root : {"/sys/fs/cgroup/cpu,cpuacct", "/sys/fs/cgroup/cpu"}) {
        std::ifstream q(root + path + "/cpu.cfs_quota_us"), p(root + path + "/cpu.cfs_period_us");
        double quota = 0.0, period = 0.0;
        if (q >> quota && p >> period && quota > 0.0 && period > 0.0) return quota / period;
      }
    }
  }
  return 0.0;
}

}  // namespace

CoreCount available_cores() {
  CoreCount c;
  cpu_set_t set;
  CPU_ZERO(&set);
  c.affinity = sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : 1;
  c.quota = cgroup_quota();
  c.usable = std::max(1, c.affinity);
  // A quota of 1.5 cores lets two threads run most of the time.
  if (c.quota > 0.0) c.usable = std::max(1, std::min(c.usable, static_cast<int>(std::ceil(c.quota - 1e-9))));
  return c;
}

}  // namespace entrap
