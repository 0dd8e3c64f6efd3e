// The step's team size, chosen by measurement: the full team while it is the
// faster, one thread while the machine is so busy that a descheduled thread
// holds up every barrier (issue 40, docs/journal/performance.md "On a busy machine").
// Results never depend on it: the step gives the same bits on any team.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

namespace entrap {

class TeamGovernor {
 public:
  // `threads`: the team asked for; `adapt`: false keeps it always.
  void configure(int threads, bool adapt) {
    full_ = std::max(1, threads);
    adapt_ = adapt && full_ > 1;
    // One thread until the full team is measured faster (after 4 steps).
    current_ = adapt_ ? 1 : full_;
  }
  // The team for the next step: the current choice, or the other one while
  // it is being probed.
  int team() const { return probing_ > 0 ? other() : current_; }
  // Whether one thread is the choice (not a probe of it): the team's
  // workers may sleep.
  bool parked() const { return current_ == 1 && probing_ == 0; }
  // Whether the step just recorded began a probe of the full team (its
  // threads are best woken now, ahead of it).
  bool probing_full_next() const { return probing_ == probe_len && current_ == 1; }
  // The wall time of the step just run on team(), in seconds.
  void record(double seconds) {
    if (!adapt_) return;
    ++steps_;
    if (team() == 1) ++one_thread_steps_;
    if (probing_ > 0) {
      // Two steps three times slower than the kept team's end the probe at
      // once: on a busy machine each costs a scheduler slice. (One slow
      // step alone is noise, or the other team waking: the middle of four
      // ignores it.)
      const int i = probe_len - probing_;
      probe_[i] = seconds;
      if (i >= 1 && std::min(probe_[i], probe_[i - 1]) > 3.0 * recent_median()) {
        probe_.fill(std::min(probe_[i], probe_[i - 1]));
        probing_ = 1;
      }
      if (--probing_ == 0) decide();
      return;
    }
    recent_[filled_++ % recent_.size()] = seconds;
    ++since_probe_;
    const double now = recent_median();
    // A probe when it is due, or at once when the full team got much slower
    // than when it was chosen (the machine got busy).
    if (filled_ >= recent_.size() && (since_probe_ >= interval_ || (current_ == full_ && chosen_cost_ > 0.0 && now > 1.3 * chosen_cost_))) {
      probing_ = probe_len;
      since_probe_ = 0;
    }
  }
  // Steps run, and those run on one thread although more were asked for.
  std::int64_t steps() const { return steps_; }
  std::int64_t one_thread_steps() const { return one_thread_steps_; }
  bool adaptive() const { return adapt_; }

 private:
  static constexpr int probe_len = 4;
  // The middle of four step times: the mean of the two middle ones (one slow
  // step in four is ignored, and steps of two alternating costs compare
  // alike in both windows).
  static double middle(std::array<double, 4> r) {
    std::sort(r.begin(), r.end());
    return 0.5 * (r[1] + r[2]);
  }
  int other() const { return current_ == 1 ? full_ : 1; }
  double recent_median() const { return middle(recent_); }
  void decide() {
    ++probes_;
    // The probe's cost: the faster of its last two steps (its first ones
    // pay for waking the other team and warming its caches), against the
    // middle of the kept team's last four.
    const double probed = std::min(probe_[probe_len - 1], probe_[probe_len - 2]), kept = recent_median();
    // The other team must be clearly faster (8 %) to take over. The next
    // probe waits the longer the slower the team not chosen was, so that
    // probes cost at most about 2 % (4 steps at a cost ratio r every
    // 200 (r - 1) steps), and at least twice as long as the last wait when
    // the choice stood.
    const double ratio = probed < 0.92 * kept ? kept / probed : probed / kept;
    const int wait = static_cast<int>(std::min(4096.0, 200.0 * (ratio - 1.0)));
    if (probed < 0.92 * kept) {
      current_ = other();
      chosen_cost_ = probed;
      interval_ = std::clamp(wait, 16, 4096);
    } else {
      chosen_cost_ = kept;
      interval_ = std::clamp(std::max(wait, interval_ * 2), 16, 4096);
    }
    filled_ = 0;  // (the steps before the probe are not compared again)
  }

  int full_ = 1, current_ = 1;
  bool adapt_ = false;
  int probing_ = 0;
  std::array<double, probe_len> probe_{};
  std::array<double, 4> recent_{};
  size_t filled_ = 0;
  int since_probe_ = 0, interval_ = 4;  // (the first probe after four steps)
  double chosen_cost_ = 0.0;
  std::int64_t steps_ = 0, one_thread_steps_ = 0;
  int probes_ = 0;
};

}  // namespace entrap
