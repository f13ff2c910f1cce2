// `trowel simulate`: plays held disc commands through the model's simulator and writes the
// calibration-log CSV of docs/formats.md (with u_mps, w_mps, omega_radps appended) and a
// picture of the path and of speed and yaw rate against time.
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dynamics/csv.h"
#include "dynamics/machine.h"
#include "dynamics/simulator.h"
#include "dynamics/steady_state.h"
#include "server/commands.h"
#include "server/inputs.h"
#include "server/output.h"
#include "server/svg.h"

namespace trowel::cli {
namespace {

using dynamics::kPi;

constexpr double kDegree = kPi / 180.0;

struct SimulateArgs {
  std::string machine_path;
  std::optional<double> theta1_deg, theta2_deg;
  double duration_s = 10.0;
  double step_s = 0.01;
  double sample_period_s = 0.0;
  double start_x_m = 0.0, start_y_m = 0.0, start_heading_deg = 0.0;
  std::string commands_path;
  std::string out_csv;
  std::string out_svg;
  // Measurement noise for making test logs (applied to the written pose only).
  double pose_noise_m = 0.0;
  double heading_noise_deg = 0.0;
  double outlier_fraction = 0.0;
  double outlier_m = 0.5;
  unsigned long long seed = 1;
};

// Reads a command schedule: header naming duration_s, theta1_rad, theta2_rad and optionally
// omega1_radps, omega2_radps (else the profile's disc speeds); one held command per row.
std::vector<dynamics::HeldCommand> ReadSchedule(const std::string& path,
                                                const dynamics::Machine& m) {
  std::string error;
  const auto table = dynamics::ParseCsv(ReadTextFile(path), path, &error);
  if (!table) throw CommandError(error);
  auto require = [&](const char* name) {
    const int column = dynamics::RequireCsvColumn(*table, name, &error);
    if (column < 0) throw CommandError(error);
    return column;
  };
  const int duration = require("duration_s");
  const int theta1 = require("theta1_rad");
  const int theta2 = require("theta2_rad");
  const int omega1 = table->Column("omega1_radps");
  const int omega2 = table->Column("omega2_radps");
  if ((omega1 < 0) != (omega2 < 0))
    throw CommandError(path + ": give both omega1_radps and omega2_radps columns or neither");
  if (table->rows.empty()) throw CommandError(path + ": no commands (header only)");
  std::vector<dynamics::HeldCommand> schedule;
  for (const dynamics::CsvRow& row : table->rows) {
    auto number = [&](int column, double fallback) {
      double value = fallback;
      if (column >= 0 && !dynamics::CsvNumber(*table, row, column, &value, &error))
        throw CommandError(error);
      return value;
    };
    dynamics::HeldCommand held;
    held.duration_s = number(duration, 0.0);
    held.command = {number(theta1, 0.0), number(theta2, 0.0), number(omega1, m.disc_speed_radps[0]),
                    number(omega2, m.disc_speed_radps[1])};
    CheckHeldCommand(m, held, path + " line " + std::to_string(row.line) + ": ");
    schedule.push_back(held);
  }
  return schedule;
}

std::string Format(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.10g", v);
  return buffer;
}

std::string LogCsv(const std::vector<dynamics::Sample>& samples) {
  std::string out =
      "t_s,x_m,y_m,heading_rad,theta1_rad,theta2_rad,omega1_radps,omega2_radps,u_mps,w_mps,omega_"
      "radps\n";
  for (const dynamics::Sample& s : samples) {
    const double fields[] = {s.t_s,
                             s.state.x_m,
                             s.state.y_m,
                             s.state.heading_rad,
                             s.command.theta1_rad,
                             s.command.theta2_rad,
                             s.command.omega1_radps,
                             s.command.omega2_radps,
                             s.state.u_mps,
                             s.state.w_mps,
                             s.state.omega_radps};
    for (size_t i = 0; i < std::size(fields); ++i) {
      out += Format(fields[i]);
      out += (i + 1 < std::size(fields)) ? ',' : '\n';
    }
  }
  return out;
}

// Adds the measurement errors of a tracking system to the logged pose: Gaussian position and
// heading noise, and a fraction of gross position outliers (a lost prism, a reflection).
void AddMeasurementNoise(const SimulateArgs& a, std::vector<dynamics::Sample>* samples) {
  if (a.pose_noise_m == 0.0 && a.heading_noise_deg == 0.0 && a.outlier_fraction == 0.0) return;
  std::mt19937_64 random(a.seed);
  std::normal_distribution<double> position(0.0, a.pose_noise_m);
  std::normal_distribution<double> heading(0.0, a.heading_noise_deg * kDegree);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (dynamics::Sample& s : *samples) {
    if (a.pose_noise_m > 0.0) {
      s.state.x_m += position(random);
      s.state.y_m += position(random);
    }
    if (a.heading_noise_deg > 0.0) s.state.heading_rad += heading(random);
    if (a.outlier_fraction > 0.0 && unit(random) < a.outlier_fraction) {
      const double direction = 2.0 * kPi * unit(random);
      s.state.x_m += a.outlier_m * std::cos(direction);
      s.state.y_m += a.outlier_m * std::sin(direction);
    }
  }
}

std::string Picture(const dynamics::Machine& m, const std::vector<dynamics::Sample>& samples,
                    const std::string& title) {
  svg::Canvas canvas(900.0, 40.0);
  std::vector<svg::Point2> path;
  for (const auto& s : samples) path.push_back({s.state.x_m, s.state.y_m});
  svg::Style trace;
  trace.stroke = svg::PaletteColour(0);
  trace.stroke_width_px = 2.0;
  // Disc outlines at the start and the end show the machine's size against its path.
  svg::Style disc;
  disc.stroke = "#999";
  disc.fill = "#ddd";
  disc.opacity = 0.6;
  for (const auto* s : {&samples.front(), &samples.back()}) {
    const auto c = dynamics::DiscCentresAt(m, s->state.x_m, s->state.y_m, s->state.heading_rad);
    canvas.Circle({c.left_x_m, c.left_y_m}, m.ring_outer_radius_m, disc);
    canvas.Circle({c.right_x_m, c.right_y_m}, m.ring_outer_radius_m, disc);
  }
  canvas.Polyline(path, trace);
  svg::Style arrow;
  arrow.stroke = "#333";
  arrow.stroke_width_px = 1.5;
  canvas.Heading(path.front(), samples.front().state.heading_rad, 24, arrow);
  canvas.Heading(path.back(), samples.back().state.heading_rad, 24, arrow);
  canvas.Text(path.front(), "start", 11);
  canvas.Text(path.back(), "end", 11);
  canvas.Legend("machine centre path (site frame, m)", svg::PaletteColour(0));
  canvas.Legend("discs at start and end", "#ccc");

  svg::Chart speed{"Body velocity", "t (s)", "m/s", {}};
  svg::Series u{"u forward", svg::PaletteColour(0), {}, false};
  svg::Series w{"w lateral", svg::PaletteColour(1), {}, false};
  svg::Chart yaw{"Yaw rate", "t (s)", "rad/s", {}};
  svg::Series omega{"omega", svg::PaletteColour(2), {}, false};
  for (const auto& s : samples) {
    u.points.push_back({s.t_s, s.state.u_mps});
    w.points.push_back({s.t_s, s.state.w_mps});
    omega.points.push_back({s.t_s, s.state.omega_radps});
  }
  speed.series = {u, w};
  yaw.series = {omega};
  return svg::RenderWithCharts(canvas, title, {speed, yaw});
}

// "the run needs 1e+14 simulator steps, beyond the limit of 5e+06 (...)"
std::string Limit(const char* what, double needed, double limit, const char* hint) {
  std::ostringstream s;
  s << "the run needs " << needed << " " << what << ", beyond the limit of " << limit << " ("
    << hint << ")";
  return s.str();
}

void RunSimulate(const SimulateArgs& a) {
  const dynamics::Machine machine = LoadMachine(a.machine_path);
  CheckWritable({a.out_csv, a.out_svg});
  const bool held = a.theta1_deg || a.theta2_deg;
  if (held && !a.commands_path.empty())
    throw CommandError("give either --theta1-deg/--theta2-deg or --commands, not both");
  if (!held && a.commands_path.empty())
    throw CommandError("give --theta1-deg and --theta2-deg, or a --commands schedule");
  if (held && !(a.theta1_deg && a.theta2_deg))
    throw CommandError("give both --theta1-deg and --theta2-deg");
  if (!std::isfinite(a.duration_s) || !(a.duration_s > 0.0))
    throw CommandError("--duration-s must be a positive number");
  if (a.pose_noise_m < 0.0 || a.heading_noise_deg < 0.0 ||
      !(a.outlier_fraction >= 0.0 && a.outlier_fraction <= 1.0) || a.outlier_m < 0.0)
    throw CommandError("noise options must be non-negative and --outlier-fraction within [0, 1]");
  dynamics::SimulationOptions options;
  options.step_s = a.step_s;
  options.sample_period_s = a.sample_period_s;
  CheckSimulationOptions(options, Naming::kFlag);
  std::string error;

  std::vector<dynamics::HeldCommand> schedule;
  std::string title;
  if (held) {
    dynamics::HeldCommand h;
    h.command = {*a.theta1_deg * kDegree, *a.theta2_deg * kDegree, machine.disc_speed_radps[0],
                 machine.disc_speed_radps[1]};
    h.duration_s = a.duration_s;
    if (!dynamics::ValidateCommand(machine, h.command, &error)) throw CommandError(error);
    schedule.push_back(h);
    std::ostringstream t;
    t << "trowel simulate: theta1 = " << *a.theta1_deg << " deg, theta2 = " << *a.theta2_deg
      << " deg, " << a.duration_s << " s (" << machine.name << ")";
    title = t.str();
  } else {
    schedule = ReadSchedule(a.commands_path, machine);
    title = "trowel simulate: " + a.commands_path + " (" + machine.name + ")";
  }

  const SimulationSize size = SizeOf(schedule, options);
  if (size.steps > kMaxSimulationSteps)
    throw CommandError(Limit("simulator steps", size.steps, kMaxSimulationSteps,
                             "shorten the run or raise --step-s"));
  if (size.samples > kMaxSimulationSamples)
    throw CommandError(
        Limit("samples", size.samples, kMaxSimulationSamples, "raise --sample-period-s"));

  dynamics::State start;
  start.x_m = a.start_x_m;
  start.y_m = a.start_y_m;
  start.heading_rad = a.start_heading_deg * kDegree;
  std::vector<dynamics::Sample> samples = dynamics::Simulate(machine, start, schedule, options);
  const std::string picture = a.out_svg.empty() ? "" : Picture(machine, samples, title);
  AddMeasurementNoise(a, &samples);

  std::vector<PendingFile> files = {{a.out_csv, LogCsv(samples)}};
  if (!a.out_svg.empty()) files.push_back({a.out_svg, picture});
  CommitAll(files);

  const dynamics::Sample& end = samples.back();
  std::printf(
      "simulated %.3f s in %zu samples: end pose x = %.4f m, y = %.4f m, heading = %.2f deg; "
      "u = %.5f m/s, w = %.5f m/s, omega = %.5f rad/s\n",
      end.t_s, samples.size(), end.state.x_m, end.state.y_m, end.state.heading_rad / kDegree,
      end.state.u_mps, end.state.w_mps, end.state.omega_radps);
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd =
      app.add_subcommand("simulate", "Simulate held disc commands; write a log CSV and an SVG");
  cmd->add_option("--machine", args->machine_path,
                  "Machine profile JSON (default: paper-reference)");
  cmd->add_option("--theta1-deg", args->theta1_deg, "Left disc tilt, degrees");
  cmd->add_option("--theta2-deg", args->theta2_deg, "Right disc tilt, degrees");
  cmd->add_option("--duration-s", args->duration_s, "How long the tilts are held (default 10)");
  cmd->add_option("--step-s", args->step_s, "RK4 step (default 0.01)");
  cmd->add_option("--sample-period-s", args->sample_period_s,
                  "Time between written samples, a multiple of the step (default: every step)");
  cmd->add_option("--commands", args->commands_path,
                  "CSV schedule: duration_s,theta1_rad,theta2_rad[,omega1_radps,omega2_radps]");
  cmd->add_option("--start-x-m", args->start_x_m, "Start position x (site frame)");
  cmd->add_option("--start-y-m", args->start_y_m, "Start position y (site frame)");
  cmd->add_option("--start-heading-deg", args->start_heading_deg, "Start heading, CCW from +x");
  cmd->add_option("-o,--output", args->out_csv, "Output log CSV")->required();
  cmd->add_option("--svg", args->out_svg, "Output picture");
  cmd->add_option("--pose-noise-m", args->pose_noise_m,
                  "Std. dev. of position noise added to the log");
  cmd->add_option("--heading-noise-deg", args->heading_noise_deg,
                  "Std. dev. of heading noise added to the log");
  cmd->add_option("--outlier-fraction", args->outlier_fraction,
                  "Fraction of samples given a position outlier");
  cmd->add_option("--outlier-m", args->outlier_m, "Size of a position outlier (default 0.5)");
  cmd->add_option("--seed", args->seed, "Seed of the noise generator (default 1)");
  cmd->callback([args] { RunSimulate(*args); });
}

}  // namespace trowel::cli
