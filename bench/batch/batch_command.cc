#include "bench/batch/batch_command.h"

#include <cstdio>
#include <thread>

#include "bench/batch/batch.h"
#include "bench/batch/merge.h"
#include "bench/batch/suite.h"
#include "sim/core/input_error.h"

namespace usvs::bench {

int bench_command(const BenchArguments& a) {
  const Suite suite = load_suite(a.suite, a.trials);
  BatchOptions options;
  options.jobs = a.jobs > 0 ? a.jobs : std::max(1u, std::thread::hardware_concurrency());
  options.shard = parse_shard(a.shard);
  options.resume = a.resume;
  options.force = a.force;
  if (a.force && a.resume) throw InputError("command line", "--force", "", "either --force or --resume, not both");
  options.limit = a.limit;
  options.out = a.out;
  if (options.out.empty()) {
    options.out = "out/bench/" + suite.name;
    if (options.shard.count > 1)
      options.out += "-shard-" + std::to_string(options.shard.index) + "-of-" + std::to_string(options.shard.count);
  }
  retain_freed_memory();
  const BatchReport r = run_batch(suite, options);
  std::fputs(summary_table(r.summary).c_str(), stdout);
  std::printf("%s: %ld of %ld jobs done (%ld now, %ld before%s) in %.1f s with %d threads: %.2f trials/s; "
              "%d worlds built in %.2f s\n",
              suite.name.c_str(), r.done, r.jobs_in_shard, r.run_now, r.done_before,
              r.truncated_tail ? ", a partial last line dropped" : "", r.elapsed_s, options.jobs,
              r.elapsed_s > 0 ? r.run_now / r.elapsed_s : 0.0, r.worlds_built, r.world_build_s);
  std::printf("wrote %s/results.csv and %s/summary.json\n", options.out.c_str(), options.out.c_str());
  return 0;
}

int merge_command(const std::vector<std::string>& inputs, const std::string& out) {
  const MergeReport r = merge_outputs(inputs, out);
  std::fputs(summary_table(r.summary).c_str(), stdout);
  std::printf("merged %zu outputs: %ld of %ld jobs (%ld duplicates dropped)\n", inputs.size(), r.rows, r.jobs_total,
              r.duplicates);
  std::printf("wrote %s/results.csv and %s/summary.json\n", out.c_str(), out.c_str());
  if (r.rows < r.jobs_total) {
    std::fprintf(stderr, "usvs merge: %ld jobs missing; run `usvs bench SUITE --out %s --resume` to complete them\n",
                 r.jobs_total - r.rows, out.c_str());
    return 3;
  }
  return 0;
}

}  // namespace usvs::bench
