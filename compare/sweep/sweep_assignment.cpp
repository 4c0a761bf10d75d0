#include "compare/sweep/sweep_assignment.hpp"

#include <algorithm>
#include <functional>
#include <queue>

namespace silo {

double run_particle_steps(double grains, double simulated_time, double dt) {
  return grains * simulated_time / dt;
}

void sort_largest_first(std::vector<SweepRunTask>& tasks) {
  std::stable_sort(tasks.begin(), tasks.end(),
                   [](const SweepRunTask& a, const SweepRunTask& b) { return a.cost > b.cost; });
}

SweepAssignment assign_largest_first(std::vector<SweepRunTask> tasks, int ranks) {
  sort_largest_first(tasks);
  SweepAssignment a;
  a.ranks.resize(static_cast<std::size_t>(ranks));
  a.load.assign(static_cast<std::size_t>(ranks), 0.0);
  for (const SweepRunTask& t : tasks) {
    // min_element takes the first of equal loads: the lowest rank.
    const auto least = static_cast<std::size_t>(std::min_element(a.load.begin(), a.load.end()) - a.load.begin());
    a.ranks[least].push_back(t);
    a.load[least] += t.cost;
  }
  return a;
}

double finish_time(const std::vector<SweepRunTask>& tasks, int threads) {
  // The threads' free times; the next task goes to the earliest.
  std::priority_queue<double, std::vector<double>, std::greater<>> free_at;
  for (int k = 0; k < threads; ++k) free_at.push(0.0);
  double last = 0;
  for (const SweepRunTask& t : tasks) {
    const double end = free_at.top() + t.cost;
    free_at.pop();
    free_at.push(end);
    last = std::max(last, end);
  }
  return last;
}

Makespan makespan(const SweepAssignment& a, int threads) {
  Makespan m;
  for (std::size_t r = 0; r < a.ranks.size(); ++r) {
    const double t = finish_time(a.ranks[r], threads);
    if (t > m.cost) m = {t, static_cast<int>(r)};
  }
  return m;
}

}  // namespace silo
