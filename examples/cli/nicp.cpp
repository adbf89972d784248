// `morphage nicp`: non-rigid ICP of a template mesh onto a scan (mesh or point cloud), keeping
// the template's topology and UVs.
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/registration/io/landmark_file.hpp>
#include <morphage/registration/non_rigid_icp.hpp>

#include <morphage/io/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "common.hpp"
#include "progress_bar.hpp"

namespace morphage_cli {
namespace {

std::vector<double> parseStiffness(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double x = std::stod(item, &used);
      if (used != item.size()) throw std::invalid_argument(item);
      v.push_back(x);
    } catch (const std::exception&) {
      throw morphage_cli::OptionError("--stiffness: '" + item + "' is not a number (expected e.g. 50,20,5,2)");
    }
  }
  if (v.empty()) throw morphage_cli::OptionError("--stiffness: empty list");
  return v;
}

void run(const std::string& templPath, const std::string& targetPath, const std::string& outPath,
         const std::string& landmarksPath, const std::string& stiffness, const std::string& reportPath, bool quiet, bool strict,
         morphage::NonRigidICPOptions opt) {
  morphage::OutputSet::checkWritable(outPath);  // before the long work
  if (!reportPath.empty()) morphage::OutputSet::checkWritable(reportPath);
  const auto templ = morphage::readMesh<double>(templPath);
  const auto target = morphage::readMesh<double>(targetPath);
  if (templ.numFaces() == 0) throw morphage::InvalidArgument(templPath + ": the template has no triangles");
  if (target.numVertices() == 0) throw morphage::InvalidArgument(targetPath + ": the target has no vertices");
  opt.stiffness = parseStiffness(stiffness);
  if (opt.maxIterationsPerLevel < 1 || opt.maxIterationsPerLevel > 10000)
    throw morphage_cli::OptionError("--max-iterations must be in 1..10000, got " + std::to_string(opt.maxIterationsPerLevel));
  if (!(opt.medianChangeTolerance > 0 && opt.medianChangeTolerance < 1))
    throw morphage_cli::OptionError("--tolerance must be in (0, 1), got " + std::to_string(opt.medianChangeTolerance));
  if (opt.andersonDepth < 0 || opt.andersonDepth > 50)
    throw morphage_cli::OptionError("--anderson must be in 0..50, got " + std::to_string(opt.andersonDepth));
  morphage::NonRigidICP<morphage::TriangleMesh<double>> nicp(templ, opt);
  if (!landmarksPath.empty()) nicp.setLandmarks(morphage::readLandmarks(landmarksPath, templ.numVertices()));
  morphage::NonRigidICPResult<double> res;
  {
    ProgressBar bar("nicp", !quiet);
    res = nicp.compute(target, bar.callback());
  }
  morphage::TriangleMesh<double> out = templ;  // topology, UVs, texture name
  out.vertices = res.vertices;
  out.normals.resize(0, 3);  // stale after the deformation
  const auto& r = res.report;
  if (strict && !r.converged) {
    std::string why;
    for (const auto& l : r.levels)
      if (!l.converged) {
        why = "level with stiffness " + std::to_string(l.stiffness) + " matched " +
              std::to_string(int(100 * l.matchedFraction)) + "% of the vertices" +
              (l.iterations == opt.maxIterationsPerLevel ? " and reached --max-iterations " + std::to_string(l.iterations) +
                                                               " before the median change fell below --tolerance"
                                                         : "");
        break;
      }
    throw morphage::NumericalError("nicp --strict: the registration did not converge (" + why + "); nothing written");
  }
  // The mesh and the report as one unit: both or neither.
  morphage::OutputSet files;
  files.stageFile(outPath, [&](const std::string& tmp) { morphage::writeMesh(tmp, out); });
  if (!reportPath.empty()) {
    Json j;
    j["template"] = templPath;
    j["target"] = targetPath;
    j["template_vertices"] = templ.numVertices();
    j["target_vertices"] = target.numVertices();
    j["target_is_point_cloud"] = target.numFaces() == 0;
    j["iterations"] = r.iterations;
    j["mean_distance"] = r.meanDistance;
    j["converged"] = r.converged;
    j["seconds"] = r.seconds;
    j["analyze_seconds"] = r.analyzeSeconds;
    j["flipped_normal_parts"] = r.flippedNormalParts;
    j["flipped_triangles"] = r.flippedTriangles;
    j["stiffened_vertices"] = r.stiffenedVertices;
    Json levels = Json::array();
    for (const auto& l : r.levels)
      levels.push_back(jsonObject({{"stiffness", l.stiffness}, {"landmark_weight", l.landmarkWeight}, {"iterations", l.iterations},
                        {"median_change", l.medianChange}, {"mean_distance", l.meanDistance},
                        {"matched_fraction", l.matchedFraction}, {"converged", l.converged},
                        {"reached_iteration_cap", !l.converged && l.iterations == opt.maxIterationsPerLevel},
                        {"factorizations", l.factorizations}, {"acceleration_rejected", l.accelerationRejected},
                        {"flip_repairs", l.flipRepairs}, {"flipped_triangles", l.flippedTriangles},
                        {"search_seconds", l.searchSeconds}, {"factor_seconds", l.factorSeconds},
                        {"solve_seconds", l.solveSeconds}}));
    j["levels"] = levels;
    files.addBytes(reportPath, jsonText(j));
  }
  files.commit();
  if (!quiet)
    std::fprintf(stderr, "nicp: %zu vertices onto %zu, %d iterations in %.2f s, mean distance %.4g\n", templ.numVertices(),
                 target.numVertices(), r.iterations, r.seconds, r.meanDistance);
}

void setup(CLI::App& app) {
  auto* c = app.add_subcommand("nicp", "Non-rigid ICP registration of a template mesh onto a scan (mesh or point cloud)");
  auto templ = std::make_shared<std::string>();
  auto target = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto landmarks = std::make_shared<std::string>();
  auto strict = std::make_shared<bool>(false);
  auto stiffness = std::make_shared<std::string>("50,20,5,2,0.8,0.5,0.35,0.2");
  auto report = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  auto opt = std::make_shared<morphage::NonRigidICPOptions>();
  c->add_option("--template", *templ, "template mesh (.obj/.ply/.off)")->required();
  c->add_option("--target", *target, "target mesh or point cloud (.obj/.ply/.off; zero faces = point cloud)")->required();
  c->add_option("--out", *out, "registered template (same topology and UVs)")->required();
  c->add_option("--landmarks", *landmarks, "lines 'template_vertex_index x y z' (target points)");
  c->add_option("--stiffness", *stiffness, "decreasing stiffness schedule, comma separated")->capture_default_str();
  c->add_option("--report", *report, "per-level report as JSON");
  c->add_option("--tolerance", opt->medianChangeTolerance,
                "a level stops when the median vertex change is below this fraction of the aligned template's diagonal")
      ->capture_default_str();
  c->add_option("--max-iterations", opt->maxIterationsPerLevel,
                "safety net: iterations per level at most (a level that reaches it is reported as not converged)")
      ->capture_default_str();
  c->add_option("--anderson", opt->andersonDepth, "Anderson acceleration depth (0: plain ICP steps)")->capture_default_str();
  c->add_flag("--quiet", *quiet, "no progress bar");
  c->add_flag("--strict", *strict, "fail (exit 1, nothing written) unless every level converged with enough matches");
  c->callback([=] { run(*templ, *target, *out, *landmarks, *stiffness, *report, *quiet, *strict, *opt); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
