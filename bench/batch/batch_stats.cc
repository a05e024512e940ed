#include "bench/batch/batch_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace usvs::bench {
namespace {

nlohmann::json number_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

nlohmann::json quantiles(const std::vector<double>& v) {
  return {{"median", number_or_null(percentile(v, 0.5))}, {"p95", number_or_null(percentile(v, 0.95))},
          {"count", v.size()}};
}

nlohmann::json spread(const std::vector<double>& v) {
  return {{"median", number_or_null(percentile(v, 0.5))},
          {"max", number_or_null(v.empty() ? NAN : *std::max_element(v.begin(), v.end()))}};
}

// Counts, most frequent first (ties by text), at most `limit` entries.
nlohmann::json top_counts(const std::map<std::string, long>& counts, size_t limit) {
  std::vector<std::pair<std::string, long>> v(counts.begin(), counts.end());
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  nlohmann::json out = nlohmann::json::array();
  for (size_t k = 0; k < v.size() && k < limit; ++k) out.push_back({{"reason", v[k].first}, {"count", v[k].second}});
  return out;
}

struct Tally {
  long trials = 0, recovered = 0, unobservable = 0, imprecise = 0, ambiguous = 0, failed = 0, converged = 0;
  long tracked = 0;  // a moving target followed to the end (a success; the key appears only when > 0)
  long observable_targets = 0;  // trials whose L(s*) had full rank
  void add(const TrialRow& r) {
    ++trials;
    converged += r.converged;
    observable_targets += r.pose_observable;
    if (r.outcome == "recovered") ++recovered;
    else if (r.outcome == "unobservable") ++unobservable;
    else if (r.outcome == "imprecise") ++imprecise;
    else if (r.outcome == "ambiguous") ++ambiguous;
    else if (r.outcome == "tracked") ++tracked;
    else ++failed;
  }
  long successes() const { return recovered + unobservable + tracked; }
  // What the success rate measures: the pose where the features can fix it, the image where they
  // cannot (scenarios A, B, D), or both when the trials of one tally mix the two.
  const char* success_measure() const {
    if (unobservable == 0) return "pose_recovered";
    return observable_targets == 0 ? "image_converged" : "mixed";
  }
  nlohmann::json rate(long k) const {
    return trials ? nlohmann::json(static_cast<double>(k) / trials) : nlohmann::json();
  }
  nlohmann::json to_json() const {
    const Interval w = wilson_interval(successes(), trials);
    nlohmann::json j = {{"trials", trials},
            {"recovered", recovered},
            {"unobservable", unobservable},
            {"imprecise", imprecise},
            {"ambiguous", ambiguous},
            {"failed", failed},
            {"converged", converged},
            {"success_measure", success_measure()},
            {"success_rate", rate(successes())},
            {"success_wilson95", {w.low, w.high}},
            {"recovered_rate", rate(recovered)},
            {"unobservable_rate", rate(unobservable)},
            {"imprecise_rate", rate(imprecise)},
            {"ambiguous_rate", rate(ambiguous)}};
    if (tracked) j["tracked"] = tracked;
    return j;
  }
};


}  // namespace

Interval wilson_interval(long k, long n, double z) {
  if (n <= 0) return {0, 1};
  const double p = static_cast<double>(k) / n, z2 = z * z, denominator = 1 + z2 / n;
  const double centre = (p + z2 / (2 * n)) / denominator;
  const double half = z / denominator * std::sqrt(p * (1 - p) / n + z2 / (4.0 * n * n));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1) * std::clamp(p, 0.0, 1.0);
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

double mcnemar_exact_p(long b, long c) {
  const long n = b + c, k = std::min(b, c);
  if (n == 0) return 1;
  // 2 * P(X <= k), X ~ Binomial(n, 1/2), summed in log space.
  double sum = 0;
  for (long i = 0; i <= k; ++i)
    sum += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) - n * std::log(2.0));
  return std::min(1.0, 2 * sum);
}

nlohmann::json summarize(const Suite& suite, std::vector<TrialRow> rows, long jobs_expected) {
  sort_rows(suite, rows);
  const int configurations = suite.configuration_count();
  std::vector<std::vector<const TrialRow*>> by_configuration(configurations);
  for (const TrialRow& r : rows) by_configuration[r.job % configurations].push_back(&r);

  nlohmann::json s;
  s["suite"] = suite.name;
  s["description"] = suite.description;
  s["fingerprint"] = suite.fingerprint();
  s["seed"] = suite.seed;
  s["trials_per_configuration"] = suite.trials;
  s["scenes"] = suite.scenes;
  s["methods"] = nlohmann::json::array();
  for (const SuiteMethod& m : suite.methods) s["methods"].push_back({{"name", m.name}, {"overrides", m.overrides}});
  s["sweeps"] = nlohmann::json::array();
  for (const SuiteSweep& w : suite.sweeps) {
    s["sweeps"].push_back({{"key", w.key}, {"values", w.values}});
    if (w.own_trials) s["sweeps"].back()["own_trials"] = true;
  }
  s["start_distribution"] = distribution_name(suite.distribution);
  s["levels"] = nlohmann::json::array();
  for (size_t k = 0; k < suite.levels.size(); ++k) {
    nlohmann::json l = suite.levels[k].to_json(suite.distribution);
    l["index"] = k;
    l["label"] = suite.levels[k].label(suite.distribution);
    s["levels"].push_back(l);
  }
  s["jobs_expected"] = jobs_expected;
  s["jobs_done"] = rows.size();
  s["complete"] = static_cast<long>(rows.size()) >= jobs_expected;
  s["definitions"] = {
      {"outcome", "one per trial: recovered, unobservable, imprecise, ambiguous, or failed (by status); no trial counts "
                  "twice"},
      {"recovered", "converged in the image, L(s*) of rank 6, and the final pose within the scene's success "
                    "thresholds (success.position_mm, success.rotation_deg; default 1 mm, 1 deg)"},
      {"unobservable", "converged in the image, but L(s*) has rank < 6 (fewer features than degrees of freedom, or "
                       "a symmetric object): the features cannot fix the pose, whatever its error"},
      {"imprecise", "converged in the image with a full-rank L(s*), the pose outside the thresholds, and either "
                    "the true image at the final pose differs from the target's (true_image_error above "
                    "success.same_image_within, default 3, times stop.feature_tolerance: the sensing held the probe "
                    "off) or to first order it should not (linear_image_error within that: the pose is off along "
                    "motions the image barely sees); not a success"},
      {"ambiguous", "converged in the image with a full-rank L(s*), the pose outside the thresholds, the true images "
                    "the same although L(s*) says they should differ: another pose gives the same image"},
      {"failed", "did not converge; counted by status and reason"},
      {"success", "recovered + unobservable: the pose recovered where the features can fix it, the image converged "
                  "where they cannot; success_measure says which (pose_recovered, image_converged, mixed)"},
      {"observable_error", "the final pose error log(X*^-1 X), rotations scaled by servo.rotation_length, projected "
                           "onto the row space of L(s*): the part of the error the features see"},
      {"success_wilson95", "Wilson score interval, 95 % (z = 1.96)"},
      {"quantiles", "linear interpolation between order statistics (numpy default); iterations over converged "
                    "trials, pose errors over all trials, contour_error_* over the trials whose target was captured "
                    "with defined features and full-rank driving rows"},
      {"contour_error", "contour_error_position_mm, contour_error_rotation_deg: the RMS pose error at the servo's "
                        "equilibrium that a contour error of 0.1 mm RMS, independent over 1 mm of contour, causes at "
                        "the trial's target (first order; scales with sigma sqrt(length))"},
      {"paired", "the same trials (start offsets and seeds) under two methods: both / only_a / only_b / neither "
                 "succeeded, and the two-sided exact McNemar p-value of only_a against only_b"}};

  Tally total;
  std::vector<Tally> by_method(suite.methods.size());
  double wall_total = 0;
  nlohmann::json list = nlohmann::json::array();
  for (int c = 0; c < configurations; ++c) {
    const JobKey key = suite.job_key(c);
    nlohmann::json j;
    j["configuration"] = c;
    j["scene"] = suite.scenes[key.scene];
    j["method"] = suite.methods[key.method].name;
    j["level"] = key.level;
    j["level_label"] = suite.levels[key.level].label(suite.distribution);
    nlohmann::json sweep = nlohmann::json::object();
    const std::vector<nlohmann::json> values = suite.sweep_values(key.sweep_cell);
    for (size_t w = 0; w < suite.sweeps.size(); ++w) sweep[suite.sweeps[w].key] = values[w];
    j["sweep"] = sweep;

    Tally t;
    std::map<std::string, long> statuses, failure_status, failure_reason;
    std::vector<double> iterations, position, rotation, observable_position, observable_rotation;
    std::vector<double> position_last25, rotation_last25, start_t, start_r, contour_position, contour_rotation;
    double wall = 0;
    for (const TrialRow* r : by_configuration[c]) {
      t.add(*r);
      total.add(*r);
      by_method[key.method].add(*r);
      ++statuses[r->status];
      if (!r->converged) ++failure_status[r->status], ++failure_reason[r->reason];
      if (r->converged) iterations.push_back(r->iterations);
      position.push_back(r->position_error_mm);
      rotation.push_back(r->rotation_error_deg);
      observable_position.push_back(r->observable_position_error_mm);
      observable_rotation.push_back(r->observable_rotation_error_deg);
      position_last25.push_back(r->position_error_mm_last25);
      rotation_last25.push_back(r->rotation_error_deg_last25);
      // Only where the target was captured with defined features (0 and nan otherwise).
      if (r->contour_error_position_mm > 0) contour_position.push_back(r->contour_error_position_mm);
      if (r->contour_error_rotation_deg > 0) contour_rotation.push_back(r->contour_error_rotation_deg);
      start_t.push_back(r->start_translation_mm);
      start_r.push_back(r->start_rotation_deg);
      wall += r->wall_time_s;
    }
    wall_total += wall;
    j.update(t.to_json());
    j["status_counts"] = statuses;
    j["failures_by_status"] = failure_status;
    j["failures_by_reason"] = top_counts(failure_reason, 10);
    j["iterations"] = quantiles(iterations);
    j["position_error_mm"] = quantiles(position);
    j["rotation_error_deg"] = quantiles(rotation);
    j["observable_position_error_mm"] = quantiles(observable_position);
    j["observable_rotation_error_deg"] = quantiles(observable_rotation);
    j["position_error_mm_last25"] = quantiles(position_last25);
    j["rotation_error_deg_last25"] = quantiles(rotation_last25);
    j["contour_error_position_mm"] = quantiles(contour_position);
    j["contour_error_rotation_deg"] = quantiles(contour_rotation);
    j["start_translation_mm"] = spread(start_t);
    j["start_rotation_deg"] = spread(start_r);
    if (suite.tracking) {
      // Over the trials that tracked to the end (a failed one has no tracking window): the
      // moving-target measures of results.csv.
      for (const ScoreField& f : score_fields()) {
        if (!f.tracking || !f.in_results || f.kind != ScoreKind::number) continue;
        std::vector<double> v;
        for (const TrialRow* r : by_configuration[c])
          if (r->outcome == "tracked") v.push_back(f.get(*r));
        j[f.name] = quantiles(v);
      }
    }
    j["wall_time_s_mean"] = t.trials ? nlohmann::json(wall / t.trials) : nlohmann::json();
    j["throughput_trials_per_cpu_s"] = wall > 0 ? nlohmann::json(t.trials / wall) : nlohmann::json();
    list.push_back(std::move(j));
  }
  s["configurations"] = std::move(list);
  s["totals"] = total.to_json();
  nlohmann::json methods = nlohmann::json::array();
  for (size_t m = 0; m < suite.methods.size(); ++m) {
    nlohmann::json j = by_method[m].to_json();
    j["method"] = suite.methods[m].name;
    methods.push_back(std::move(j));
  }
  s["by_method"] = std::move(methods);

  // Paired comparisons: per scene and cell, every pair of methods over the trials both ran.
  nlohmann::json paired = nlohmann::json::array();
  const int method_count = static_cast<int>(suite.methods.size());
  for (int scene = 0; scene < static_cast<int>(suite.scenes.size()) && method_count > 1; ++scene)
    for (int cell = 0; cell < suite.cell_count(); ++cell)
      for (int a = 0; a < method_count; ++a)
        for (int b = a + 1; b < method_count; ++b) {
          auto configuration = [&](int method) {
            JobKey k;
            k.scene = scene, k.method = method, k.level = cell / suite.sweep_cell_count(),
            k.sweep_cell = cell % suite.sweep_cell_count();
            return suite.job_index(k);  // trial 0: the configuration number
          };
          std::map<int, bool> success_a;
          for (const TrialRow* r : by_configuration[configuration(a)]) success_a[r->trial] = trial_succeeded(*r);
          long both = 0, only_a = 0, only_b = 0, neither = 0;
          for (const TrialRow* r : by_configuration[configuration(b)]) {
            const auto it = success_a.find(r->trial);
            if (it == success_a.end()) continue;
            if (it->second && trial_succeeded(*r)) ++both;
            else if (it->second) ++only_a;
            else if (trial_succeeded(*r)) ++only_b;
            else ++neither;
          }
          const JobKey key = suite.job_key(configuration(a));
          nlohmann::json sweep = nlohmann::json::object();
          const std::vector<nlohmann::json> values = suite.sweep_values(key.sweep_cell);
          for (size_t w = 0; w < suite.sweeps.size(); ++w) sweep[suite.sweeps[w].key] = values[w];
          paired.push_back({{"scene", suite.scenes[scene]}, {"level", key.level}, {"sweep", sweep},
                            {"method_a", suite.methods[a].name}, {"method_b", suite.methods[b].name},
                            {"pairs", both + only_a + only_b + neither}, {"both", both}, {"only_a", only_a},
                            {"only_b", only_b}, {"neither", neither},
                            {"mcnemar_p", mcnemar_exact_p(only_a, only_b)}});
        }
  s["paired"] = std::move(paired);
  s["timing"] = {{"trial_wall_time_s_total", wall_total},
                 {"throughput_trials_per_cpu_s", wall_total > 0 ? nlohmann::json(rows.size() / wall_total) : nlohmann::json()}};
  return s;
}

nlohmann::json without_timing(const nlohmann::json& summary) {
  nlohmann::json s = summary;
  s.erase("timing");
  if (s.contains("configurations"))
    for (auto& c : s["configurations"]) {
      for (auto it = c.begin(); it != c.end();) {
        const std::string& k = it.key();
        if (k.find("wall") != std::string::npos || k.find("throughput") != std::string::npos) it = c.erase(it);
        else ++it;
      }
    }
  return s;
}

}  // namespace usvs::bench
