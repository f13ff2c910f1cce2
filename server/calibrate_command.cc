// `trowel calibrate`: fits the mortar parameters of a machine profile to logged runs
// (dynamics/calibration.h) and writes the fitted profile, a report and a picture of the fit.
//
//   trowel calibrate RUN.csv... [--machine FILE] [--fit k,mu[,stick_ratio]] -o FITTED.json
//                   [--report REPORT.json] [--svg FIT.svg]
//
// Every input is read and checked, and the fit done, before anything is written; a bad log, a
// fit that fails or does not converge, or a fitted profile that would not load again, writes
// nothing.
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "coverage/geometry.h"
#include "dynamics/calibration.h"
#include "dynamics/calibration_log.h"
#include "dynamics/machine.h"
#include "server/commands.h"
#include "server/inputs.h"
#include "server/messages.h"
#include "server/output.h"
#include "server/svg.h"

namespace trowel::cli {
namespace {

using dynamics::kPi;

constexpr double kDegree = kPi / 180.0;

struct CalibrateArgs {
  std::vector<std::string> logs;
  std::string machine_path;
  std::string fit = "k,mu";
  std::string out_profile;
  std::string out_report;
  std::string out_svg;
  double window_s = dynamics::CalibrationOptions{}.window_s;
  double position_sigma_m = dynamics::CalibrationOptions{}.position_sigma_m;
  double heading_sigma_deg = dynamics::CalibrationOptions{}.heading_sigma_rad / kDegree;
  int max_iterations = dynamics::CalibrationOptions{}.max_iterations;
};

// Forward speed and yaw rate from the logged poses by central differences (the log holds no
// velocities), for comparison with the fitted replay. Glitches show as spikes, as they should.
struct LoggedRates {
  std::vector<svg::Point> speed, yaw_rate;
};
LoggedRates RatesFromPoses(const dynamics::CalibrationRun& run) {
  LoggedRates rates;
  const auto& s = run.samples;
  for (size_t i = 1; i + 1 < s.size(); ++i) {
    const double dt = s[i + 1].t_s - s[i - 1].t_s;
    const double dx = s[i + 1].x_m - s[i - 1].x_m, dy = s[i + 1].y_m - s[i - 1].y_m;
    const double h = s[i].heading_rad;
    const double dh = coverage::WrapAngle(s[i + 1].heading_rad - s[i - 1].heading_rad);
    rates.speed.push_back({s[i].t_s, (dx * std::cos(h) + dy * std::sin(h)) / dt});
    rates.yaw_rate.push_back({s[i].t_s, dh / dt});
  }
  return rates;
}

std::string Picture(const std::vector<dynamics::CalibrationRun>& runs,
                    const dynamics::CalibrationResult& r) {
  svg::Canvas canvas(900.0, 40.0);
  std::vector<svg::Chart> charts;
  for (size_t k = 0; k < runs.size(); ++k) {
    const std::string colour = svg::PaletteColour(static_cast<int>(k));
    const dynamics::RunFit& fit = r.runs[k];
    svg::Style logged;
    logged.stroke = colour;
    logged.stroke_width_px = 1.0;
    logged.opacity = 0.6;
    logged.dash = "3 2";
    std::vector<svg::Point2> path;
    for (const auto& s : runs[k].samples) path.push_back({s.x_m, s.y_m});
    canvas.Polyline(path, logged);
    // The fitted replay, one polyline per window (each starts from its own fitted state).
    svg::Style fitted;
    fitted.stroke = colour;
    fitted.stroke_width_px = 2.0;
    for (size_t w = 0; w < fit.window_starts.size(); ++w) {
      const size_t begin = static_cast<size_t>(fit.window_starts[w]);
      const size_t end = w + 1 < fit.window_starts.size()
                             ? static_cast<size_t>(fit.window_starts[w + 1])
                             : fit.fitted.size();
      std::vector<svg::Point2> piece;
      for (size_t i = begin; i < end; ++i)
        piece.push_back({fit.fitted[i].state.x_m, fit.fitted[i].state.y_m});
      canvas.Polyline(piece, fitted);
    }
    canvas.Text(path.front(), runs[k].source, 11, colour);
    canvas.Legend(runs[k].source + ": logged (dashed), fitted (solid)", colour);

    const LoggedRates rates = RatesFromPoses(runs[k]);
    svg::Series logged_speed{"logged (from poses)", "#999", rates.speed, true};
    svg::Series fitted_speed{"fitted", colour, {}, false};
    svg::Series logged_yaw{"logged (from poses)", "#999", rates.yaw_rate, true};
    svg::Series fitted_yaw{"fitted", colour, {}, false};
    for (const auto& s : fit.fitted) {
      fitted_speed.points.push_back({s.t_s, s.state.u_mps});
      fitted_yaw.points.push_back({s.t_s, s.state.omega_radps});
    }
    charts.push_back(
        {runs[k].source + ": forward speed", "t (s)", "m/s", {logged_speed, fitted_speed}});
    charts.push_back({runs[k].source + ": yaw rate", "t (s)", "rad/s", {logged_yaw, fitted_yaw}});
  }
  std::string title = "trowel calibrate:";
  for (const dynamics::ParameterEstimate& e : r.estimates) {
    char buffer[160];
    if (e.identifiable)
      std::snprintf(buffer, sizeof buffer, " %s = %.6g ± %.2g",
                    dynamics::FitParameterName(e.parameter), e.value, e.std_error);
    else
      std::snprintf(buffer, sizeof buffer, " %s not identifiable (held at %.6g)",
                    dynamics::FitParameterName(e.parameter), e.value);
    title += buffer;
  }
  return svg::RenderWithCharts(canvas, title, charts);
}

void RunCalibrate(const CalibrateArgs& a) {
  const dynamics::Machine start = LoadMachine(a.machine_path);
  CheckWritable({a.out_profile, a.out_report, a.out_svg});
  dynamics::CalibrationOptions options;
  options.fit = ParseFitList(SplitList(a.fit), Naming::kFlag);
  options.window_s = a.window_s;
  options.position_sigma_m = a.position_sigma_m;
  options.heading_sigma_rad = a.heading_sigma_deg * kDegree;
  options.max_iterations = a.max_iterations;
  CheckCalibrationOptions(options, Naming::kFlag);

  std::vector<dynamics::CalibrationRun> runs;
  for (const std::string& path : a.logs) runs.push_back(ParseLog(ReadTextFile(path), path));

  const dynamics::CalibrationResult result = dynamics::Calibrate(start, runs, options);
  const dynamics::Machine fitted = FittedProfile(start, result, Naming::kFlag);

  std::vector<PendingFile> files = {{a.out_profile, dynamics::MachineToJson(fitted)}};
  if (!a.out_report.empty())
    files.push_back(
        {a.out_report,
         server::ToJson(server::ReportToMessage(start, options, result), /*pretty=*/true) + "\n"});
  if (!a.out_svg.empty()) files.push_back({a.out_svg, Picture(runs, result)});
  CommitAll(files);

  size_t samples = 0;
  for (const auto& run : runs) samples += run.samples.size();
  std::printf("calibrated %s from %zu runs (%zu samples): %d iterations, %s\n", start.name.c_str(),
              runs.size(), samples, result.iterations, result.termination.c_str());
  for (const dynamics::ParameterEstimate& e : result.estimates) {
    const char* name = dynamics::FitParameterName(e.parameter);
    if (e.identifiable)
      std::printf("  %s = %.6g ± %.2g (%.3g %%), started at %.6g\n", name, e.value, e.std_error,
                  100.0 * e.relative_std_error, e.initial);
    else
      std::printf("  %s: %s; held at %.6g\n", name, e.reason.c_str(), e.value);
  }
  for (const dynamics::RunFit& run : result.runs)
    std::printf(
        "  %s: position RMS %.4g m (%.4g m without its %d outlier samples), heading RMS %.3g deg\n",
        run.source.c_str(), run.position_rms_m, run.inlier_position_rms_m, run.outlier_samples,
        run.heading_rms_rad / kDegree);
}

}  // namespace

void AddCalibrateCommand(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "Fit mortar stiffness and friction to logged runs; write a machine profile");
  cmd->add_option("logs", args->logs, "Calibration-log CSV files, one per run")->required();
  cmd->add_option("--machine", args->machine_path,
                  "Starting machine profile JSON (default: paper-reference)");
  cmd->add_option("--fit", args->fit, "Parameters to fit: k,mu[,stick_ratio] (default k,mu)");
  cmd->add_option("-o,--output", args->out_profile, "Fitted machine profile JSON")->required();
  cmd->add_option("--report", args->out_report, "Report JSON: estimates, errors, residuals");
  cmd->add_option("--svg", args->out_svg, "Picture of logged and fitted paths and speeds");
  cmd->add_option("--window-s", args->window_s, "Shooting window length (default 5)");
  cmd->add_option("--position-sigma-m", args->position_sigma_m,
                  "Expected tracking noise of positions (default 0.01)");
  cmd->add_option("--heading-sigma-deg", args->heading_sigma_deg,
                  "Expected tracking noise of headings (default 1)");
  cmd->add_option("--max-iterations", args->max_iterations,
                  "Solver iterations per stage (default 200)");
  cmd->callback([args] { RunCalibrate(*args); });
}

}  // namespace trowel::cli
