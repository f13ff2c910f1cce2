// `trowel job`: a finishing job (zones placed over hours, pass windows, several machines) in, a
// schedule of one plan per machine out, checked zone by zone before it is called complete.
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "planner/job.h"
#include "planner/job_check.h"
#include "server/commands.h"
#include "server/job_io.h"
#include "server/output.h"
#include "server/plan_io.h"

namespace trowel::cli {
namespace {

struct JobArgs {
  std::string job_path, out_json, out_svg, out_gantt, plans_dir, check_path;
};

// A machine's name as a file name: letters, digits, '-' and '_' kept, anything else '_'.
std::string FileNameOf(const std::string& name) {
  std::string out;
  for (const char c : name)
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return out.empty() ? "machine" : out;
}

// `trowel job JOB --check SCHEDULE`: the job check on a schedule file, trusting nothing in it
// but its machines' plans (each read as `trowel check` reads a plan file).
int RunJobCheck(const JobArgs& a) {
  const planner::Job job = LoadJob(a.job_path);
  const std::string text = Ungzipped(ReadTextFile(a.check_path), a.check_path);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw CommandError(a.check_path + ": not JSON: " + e.what());
  }
  if (!doc.is_object() || !doc.contains("machines") || !doc["machines"].is_array())
    throw CommandError(a.check_path + ": missing \"machines\" (a schedule lists its machines)");
  std::vector<planner::PlanRecord> plans;
  for (size_t m = 0; m < doc["machines"].size(); ++m) {
    const nlohmann::json& entry = doc["machines"][m];
    const std::string where = a.check_path + ": machines[" + std::to_string(m) + "]";
    if (!entry.is_object() || !entry.contains("plan")) {
      planner::PlanRecord none;  // given no work
      none.machine = m < job.machines.size() ? job.machines[m].machine : dynamics::Machine{};
      plans.push_back(none);
      continue;
    }
    plans.push_back(ParsePlanJson(entry["plan"].dump(), where + ": plan"));
  }
  planner::JobCheckOptions options;
  options.min_coverage_ratio = job.options.min_coverage;
  const planner::JobCheckReport r = planner::CheckSchedule(job, plans, options);
  auto verdict = [](bool ok) { return ok ? "ok  " : "FAIL"; };
  for (size_t m = 0; m < r.machine_ok.size(); ++m)
    std::printf("%s machine %s: %s\n", verdict(r.machine_ok[m]),
                m < job.machines.size() ? job.machines[m].name.c_str() : "?",
                plans[m].trajectory.empty() ? "given no work"
                : r.machine_ok[m]           ? "its plan passes the check (coverage aside)"
                                            : r.machine_problems[m].c_str());
  for (const planner::ZonePassCoverage& c : r.coverage)
    std::printf(
        "%s zone %s pass %s: covered %.2f %% of %.1f m2 inside its window (%.2f %% of "
        "the slab's reachable part in the zone)\n",
        verdict(c.coverage_ratio >= options.min_coverage_ratio),
        job.zones[static_cast<size_t>(c.zone)].name.c_str(),
        job.passes[static_cast<size_t>(c.pass)].name.c_str(), 100.0 * c.coverage_ratio,
        c.reachable_area_m2, 100.0 * c.slab_coverage_ratio);
  std::printf("%s green concrete: %s\n", verdict(r.green_ok),
              r.green_ok ? "no disc on a zone before it opens" : r.first_green_violation.c_str());
  if (r.least_separation_m)
    std::printf("%s separation: least %.3f m (need %.3g m)\n", verdict(r.separation_ok),
                *r.least_separation_m, job.separation_m);
  else
    std::printf("ok   separation: no two machines on the slab at once\n");
  for (size_t k = 0; k < r.problems.size(); ++k)
    std::printf("%s: %s\n", k == 0 ? "first problem" : "problem", r.problems[k].c_str());
  std::printf("%s\n", r.ok() ? "schedule OK" : "schedule FAILED");
  return r.ok() ? 0 : kCheckFailed;
}

int RunJob(const JobArgs& a) {
  if (!a.check_path.empty()) return RunJobCheck(a);
  if (a.out_json.empty()) throw CommandError("--output: give the schedule file to write (-o)");
  if (!a.plans_dir.empty() && !std::filesystem::is_directory(a.plans_dir))
    throw CommandError("--plans-dir " + a.plans_dir + ": no such folder");
  const planner::Job job = LoadJob(a.job_path);
  std::vector<std::string> plan_paths;
  if (!a.plans_dir.empty())
    for (size_t m = 0; m < job.machines.size(); ++m) {
      std::string path = a.plans_dir + "/" + FileNameOf(job.machines[m].name) + ".plan.json";
      for (size_t o = 0; o < m; ++o)
        if (path == plan_paths[o])
          path = a.plans_dir + "/" + FileNameOf(job.machines[m].name) + "." + std::to_string(m) +
                 ".plan.json";
      plan_paths.push_back(path);
    }
  std::vector<std::string> outputs = {a.out_json, a.out_svg, a.out_gantt};
  outputs.insert(outputs.end(), plan_paths.begin(), plan_paths.end());
  CheckWritable(outputs);
  planner::Schedule schedule;
  try {
    ProgressBar bar;
    schedule = planner::ScheduleJob(
        job, [&](double f, const std::string& stage) { return bar.Update(f, stage); });
  } catch (const std::invalid_argument& e) {
    throw CommandError(a.job_path + ": " + e.what());
  }
  const std::string json = ScheduleToJson(job, schedule);
  std::vector<PendingFile> files = {{a.out_json, EndsWithGz(a.out_json) ? Gzipped(json) : json}};
  if (!a.out_svg.empty()) files.push_back({a.out_svg, ScheduleMapSvg(job, schedule)});
  if (!a.out_gantt.empty()) files.push_back({a.out_gantt, ScheduleGanttSvg(job, schedule)});
  // Each machine's plan on its own, for `trowel check SITE PLAN --min-coverage ...` and for the
  // machine's controller.
  for (size_t m = 0; m < plan_paths.size(); ++m)
    if (!schedule.machines[m].plan.trajectory.empty())
      files.push_back({plan_paths[m], PlanToJson(schedule.machines[m].plan)});
  CommitAll(files);

  std::printf("scheduled %s: %zu zones x %zu passes on %zu machine(s), %d part(s) per zone\n",
              job.name.empty() ? a.job_path.c_str() : job.name.c_str(), job.zones.size(),
              job.passes.size(), job.machines.size(), schedule.metrics.parts_per_zone);
  char separation[96] = "not measured (no two machines on the slab at once)";
  if (schedule.metrics.least_separation_m)
    std::snprintf(separation, sizeof separation, "%.3f m (need %.3g m)",
                  *schedule.metrics.least_separation_m, job.separation_m);
  std::printf("makespan %.1f s (%.2f h); least separation %s; least window slack %.1f s\n",
              schedule.metrics.makespan_s, schedule.metrics.makespan_s / 3600.0, separation,
              schedule.metrics.least_window_slack_s);
  for (const planner::MachineSchedule& m : schedule.machines) {
    if (m.plan.trajectory.empty()) {
      std::printf("machine %s: given no work\n", m.name.c_str());
      continue;
    }
    std::printf(
        "machine %s: on the slab from %.0f s to %.0f s, %.1f s of it waiting; %zu "
        "segments\n",
        m.name.c_str(), m.plan.trajectory.front().t_s, m.plan.trajectory.back().t_s, m.idle_s,
        m.plan.segments.size());
  }
  for (const planner::JobAssignment& s : schedule.assignments)
    std::printf(
        "  %s pass %s part %d/%d on %s: %.0f-%.0f s in window %.0f-%.0f s, zone covered "
        "%.2f %% (of the slab's reachable part in the zone, seams included, %.2f %%)\n",
        job.zones[static_cast<size_t>(s.zone)].name.c_str(),
        job.passes[static_cast<size_t>(s.pass)].name.c_str(), s.part + 1, s.part_count,
        job.machines[static_cast<size_t>(s.machine)].name.c_str(), s.start_s, s.end_s,
        s.window_start_s, s.window_end_s, 100.0 * s.checked_coverage_ratio,
        100.0 * s.checked_slab_coverage_ratio);
  for (const planner::JobIssue& i : schedule.issues) std::printf("issue: %s\n", i.message.c_str());
  if (schedule.status != planner::ScheduleStatus::kComplete && schedule.windows_missed) {
    if (schedule.machines_needed > 0)
      std::printf("%d machines of this profile would meet every window\n",
                  schedule.machines_needed);
    else
      std::printf("no count of machines up to %d was found to meet every window\n",
                  planner::kMaxMachinesTried);
  }
  std::printf("planning took %.1f s\n", schedule.metrics.planning_time_s);
  std::printf("schedule %s: %s\n",
              schedule.status == planner::ScheduleStatus::kComplete ? "complete" : "incomplete",
              schedule.status_message.c_str());
  return schedule.status == planner::ScheduleStatus::kComplete ? 0 : kPlanIncomplete;
}

}  // namespace

void AddJobCommand(CLI::App& app) {
  auto args = std::make_shared<JobArgs>();
  CLI::App* cmd = app.add_subcommand(
      "job", "Schedule a finishing job: zones, pass windows, machines; write the schedule");
  cmd->add_option("job", args->job_path, "Job JSON (docs/formats.md, \"Job\")")->required();
  cmd->add_option("-o,--output", args->out_json, "Schedule JSON (.gz: gzip'd)");
  cmd->add_option("--svg", args->out_svg, "Picture: the site, zones and each machine's path");
  cmd->add_option("--gantt", args->out_gantt, "Picture: machines against time, with the windows");
  cmd->add_option("--plans-dir", args->plans_dir,
                  "Also write each machine's plan to DIR/<machine>.plan.json (a machine given no "
                  "work gets none)");
  cmd->add_option("--check", args->check_path,
                  "Instead of scheduling, judge a schedule file of this job with the job check");
  cmd->footer(
      "Exit status: 0 where every pass of every zone is scheduled inside its window and the job "
      "check passes, 4 where not (the schedule is written and its issues say what falls short), "
      "1 on bad input (nothing written). With --check: 0 where the schedule passes the job "
      "check, 3 where it fails.");
  cmd->callback([args]() {
    const int status = RunJob(*args);
    if (status != 0) throw CheckFailed(status);
  });
}

}  // namespace trowel::cli
