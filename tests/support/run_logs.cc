#include "tests/support/run_logs.h"

#include <cmath>
#include <cstdio>
#include <random>

namespace trowel::testing {

std::string MakeRunLog(const PlanForLog& plan, const RunLogOptions& o, double* last_x,
                       double* last_y, double* last_heading) {
  struct Row {
    double t, x, y, h;
  };
  std::vector<Row> rows;
  for (const PlanForLog::Sample& q : plan.samples) {
    if (q.t_s > o.stop_at_s) break;
    if (!rows.empty() && q.t_s - rows.back().t < 0.05) continue;
    rows.push_back({q.t_s, q.x_m, q.y_m, q.heading_rad});
  }
  if (!rows.empty() && (o.push_left_m != 0.0 || o.push_turn_rad != 0.0)) {
    const Row from = rows.back();
    const double nx = -std::sin(from.h), ny = std::cos(from.h);
    for (int i = 1; i <= 30; ++i) {
      const double f = i / 30.0;
      rows.push_back({from.t + 0.1 * i, from.x + f * o.push_left_m * nx,
                      from.y + f * o.push_left_m * ny, from.h + f * o.push_turn_rad});
    }
  }
  if (!rows.empty()) {
    if (last_x) *last_x = rows.back().x;
    if (last_y) *last_y = rows.back().y;
    if (last_heading) *last_heading = rows.back().h;
  }
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> position(0.0, o.noise_m), heading(0.0, o.noise_rad);
  std::string csv = "t_s,x_m,y_m,heading_rad,theta1_rad,theta2_rad,omega1_radps,omega2_radps";
  csv += o.with_pass_column ? ",pass\n" : "\n";
  size_t seg = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    while (seg + 1 < plan.segments.size() && plan.segments[seg + 1].start_s <= r.t + 1e-9) ++seg;
    const PlanForLog::Segment& c = plan.segments[seg];
    double x = r.x + position(rng), y = r.y + position(rng);
    const double h = r.h + heading(rng);
    if (o.glitch_every > 0 && i > 0 && i + 1 < rows.size() && i % o.glitch_every == 0) {
      x += 0.8;
      y -= 0.6;
    }
    char line[320];
    std::snprintf(line, sizeof line, "%.6f,%.6f,%.6f,%.6f,%.9g,%.9g,%.9g,%.9g", r.t, x, y, h,
                  c.theta1_rad, c.theta2_rad, c.omega1_radps, c.omega2_radps);
    csv += line;
    if (o.with_pass_column) csv += "," + std::to_string(c.pass);
    csv += "\n";
  }
  return csv;
}

}  // namespace trowel::testing
