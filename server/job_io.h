// The job file and the schedule (docs/formats.md, "Job" and "Schedule"), and their pictures.
#pragma once

#include <string>

#include "planner/job.h"
#include "trowel/v1/trowel.pb.h"

namespace trowel::cli {

// Reads a job file: the site (a path relative to the job file, or inline), zones, passes,
// machines (profile null, a path relative to the job file, or inline), separation and options.
// Unknown keys, missing keys and values of the wrong type are errors naming the item; then the
// job is validated (planner::ValidateJob). Throws CommandError: "job.json: zones[2] ("Z3"): ...".
planner::Job LoadJob(const std::string& path);
// Paths are read relative to `base_dir`; with files_allowed false (a request to the service,
// which reads no files of its own) the site and every profile must be inline and a path is
// refused.
planner::Job ParseJob(const std::string& text, const std::string& source,
                      const std::string& base_dir, bool files_allowed = true);

// The schedule as the Schedule message of proto/trowel/v1/trowel.proto (what PlanJob returns):
// job, status, machines (each with its plan), assignments, metrics, issues, machines_needed.
v1::Schedule ScheduleToMessage(const planner::Job& job, const planner::Schedule& schedule);

// The same message as JSON, proto field names and zeros printed, as a plan file is written.
std::string ScheduleToJson(const planner::Job& job, const planner::Schedule& schedule);

// The site with the zones shaded by when they open and each machine's path in its colour.
std::string ScheduleMapSvg(const planner::Job& job, const planner::Schedule& schedule);

// Machines against time: each assignment a bar in its machine's row, over its window.
std::string ScheduleGanttSvg(const planner::Job& job, const planner::Schedule& schedule);

}  // namespace trowel::cli
