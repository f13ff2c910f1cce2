// The job file and the schedule (docs/formats.md, "Job" and "Schedule"), and their pictures.
#pragma once

#include <string>

#include "planner/job.h"

namespace trowel::cli {

// Reads a job file: the site (a path relative to the job file, or inline), zones, passes,
// machines (profile null, a path relative to the job file, or inline), separation and options.
// Unknown keys, missing keys and values of the wrong type are errors naming the item; then the
// job is validated (planner::ValidateJob). Throws CommandError: "job.json: zones[2] ("Z3"): ...".
planner::Job LoadJob(const std::string& path);
planner::Job ParseJob(const std::string& text, const std::string& source,
                      const std::string& base_dir);

// The schedule as JSON: job, status, machines (each with its plan, as a plan file holds it),
// assignments, metrics, issues, machines_needed.
std::string ScheduleToJson(const planner::Job& job, const planner::Schedule& schedule);

// The site with the zones shaded by when they open and each machine's path in its colour.
std::string ScheduleMapSvg(const planner::Job& job, const planner::Schedule& schedule);

// Machines against time: each assignment a bar in its machine's row, over its window.
std::string ScheduleGanttSvg(const planner::Job& job, const planner::Schedule& schedule);

}  // namespace trowel::cli
