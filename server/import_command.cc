// `trowel import`: a CAD or GIS source in, a site file out, and what was mapped printed.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "server/commands.h"
#include "server/inputs.h"
#include "server/output.h"
#include "server/site_import.h"

namespace trowel::cli {
namespace {

std::optional<std::array<double, 2>> ParsePair(const std::string& text, const char* flag) {
  if (text.empty()) return std::nullopt;
  const size_t comma = text.find(',');
  char* end = nullptr;
  std::array<double, 2> xy{};
  bool ok = comma != std::string::npos;
  if (ok) {
    const std::string a = text.substr(0, comma), b = text.substr(comma + 1);
    xy[0] = std::strtod(a.c_str(), &end);
    ok = !a.empty() && *end == '\0';
    xy[1] = std::strtod(b.c_str(), &end);
    ok = ok && !b.empty() && *end == '\0' && std::isfinite(xy[0]) && std::isfinite(xy[1]);
  }
  if (!ok) throw CommandError(std::string(flag) + " " + text + ": expected two numbers, X,Y");
  return xy;
}

struct ImportArgs {
  std::string source, out;
  ImportFlags flags;
};

void RunImport(const ImportArgs& a) {
  const ImportOptions options = a.flags.Options();
  CheckWritable({a.out});
  const ImportedSite imported = ImportSite(a.source, options);
  // The site file is written only once it reads back as a valid site.
  const coverage::Site site = ParseImportedSite(imported, a.source);
  CommitAll({{a.out, imported.geojson}});
  std::printf("imported %s -> %s: site \"%s\"\n", a.source.c_str(), a.out.c_str(),
              site.name.c_str());
  for (const std::string& line : imported.summary) std::printf("  %s\n", line.c_str());
}

}  // namespace

ImportOptions ImportFlags::Options() const {
  ImportOptions options;
  options.layer_roles = layer_roles;
  options.units = units;
  options.origin = ParsePair(origin, "--origin");
  options.origin_lonlat = ParsePair(origin_lonlat, "--origin-lonlat");
  if (options.origin_lonlat &&
      (std::fabs((*options.origin_lonlat)[0]) > 180 || std::fabs((*options.origin_lonlat)[1]) > 90))
    throw CommandError("--origin-lonlat " + origin_lonlat +
                       ": longitude must be within ±180 and latitude within ±90");
  return options;
}

void AddImportFlags(CLI::App* cmd, ImportFlags* flags) {
  cmd->add_option("--layer-role", flags->layer_roles,
                  "LAYER=ROLE: the role of a layer's features (pour, obstacle, blockout, entry, "
                  "exit, none), overriding the defaults; repeatable");
  cmd->add_option("--units", flags->units,
                  "Units of a source without a CRS: mm, cm, dm, m, in, ft, us-ft (default: a "
                  "DXF's $INSUNITS; metres for others)");
  cmd->add_option("--origin", flags->origin,
                  "X,Y in the source's coordinates that becomes the site's (0, 0) (default: the "
                  "lower-left corner of the pour's box)");
  cmd->add_option("--origin-lonlat", flags->origin_lonlat,
                  "LON,LAT that becomes the site's (0, 0), for a source with a CRS");
}

void AddImportCommand(CLI::App& app) {
  auto args = std::make_shared<ImportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "import", "Convert a CAD or GIS file (DXF, Shapefile, GeoPackage, KML, GeoJSON) to a site");
  cmd->add_option("source", args->source, "Any vector file GDAL reads")->required();
  cmd->add_option("-o,--output", args->out, "Output site GeoJSON")->required();
  AddImportFlags(cmd, &args->flags);
  cmd->callback([args] { RunImport(*args); });
}

}  // namespace trowel::cli
