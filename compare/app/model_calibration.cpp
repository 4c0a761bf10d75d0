// The calibration run and sweep --calibrated apply; see model_calibration.hpp.
#include "compare/app/model_calibration.hpp"

#include <mpi.h>

#include <algorithm>
#include <exception>

#include "compare/calibration/cell_calibration.hpp"
#include "compare/case/case_file.hpp"
#include "compare/io/json_file.hpp"

namespace siloapp {
namespace fs = std::filesystem;

namespace {

// Rank 0's `j` on every rank (collective when MPI is active with several ranks).
void broadcast_json(nlohmann::json& j, const Session& s) {
  if (!s.mpi || s.size < 2) return;
  std::string text = s.rank == 0 ? j.dump() : std::string();
  long n = static_cast<long>(text.size());
  MPI_Bcast(&n, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  text.resize(static_cast<std::size_t>(n));
  MPI_Bcast(text.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD);
  if (s.rank != 0) j = nlohmann::json::parse(text);
}

AppliedCalibration cell_calibration(const fs::path& dir, const std::vector<fs::path>& point_dirs,
                                    const CalibrationChoice& choice, const silo::CalibrationOptions& cells,
                                    const Session& s) {
  AppliedCalibration a;
  a.target = "cells";
  a.model = choice.model;
  const fs::path out = silo::cell_calibration_dir(dir, choice.model);
  a.source = "the " + choice.model + " cell calibration " + out.string() + " (pooled DEM fields of " +
             std::to_string(point_dirs.size()) + " point(s))";
  nlohmann::json shared = {{"ok", false}, {"message", "the cell calibration failed on rank 0"}};
  if (s.rank == 0) {
    try {
      silo::CellCalibrationOptions o;
      o.cells.base = cells;
      // As `calibrate --model`: the shear significance replaces the I floor unless one is given.
      if (!(choice.min_I && choice.min_I->count() > 0)) o.cells.base.min_I = 0;
      const silo::CellCalibration r = silo::calibrate_cells_result_dirs(point_dirs, dir, choice.model, o);
      a.note = silo::cell_calibration_json(r);
      shared = {{"ok", r.ok}, {"message", r.message},
                {"parameters", silo::read_rheology_block(out / "rheology.toml", out.string(), "calibration")}};
    } catch (const silo::CaseError&) {
      throw;  // a missing field: invalid input (the DEM's fields file is not what it should be)
    } catch (const std::exception& e) {  // too few flowing cells: the calibration cannot fit
      shared["message"] = e.what();
    }
  }
  broadcast_json(shared, s);
  a.ok = shared["ok"].get<bool>();
  a.message = shared["message"].get<std::string>();
  if (shared.contains("parameters")) a.parameters = shared["parameters"];
  return a;
}

}  // namespace

void add_calibration_choice_options(CLI::App* cmd, CalibrationChoice& c) {
  cmd->add_option("--target", c.target,
                  "with --calibrated: cells (the model's cell calibration, DIR/calibration/MODEL/cells/) or "
                  "discharge (DIR/calibration/MODEL/, fitted to the DEM's m_f); default: the old mu(I) cell fit")
      ->check(CLI::IsMember({"cells", "discharge"}));
  cmd->add_option("--model", c.model,
                  "with --calibrated: the model to calibrate (" + silo::rheology_model_list() + "); discharge: "
                  "default the case's rheology.model");
  c.min_I = cmd->get_option("--calibration-min-I");
}

void check_calibration_choice(CalibrationChoice& c, bool calibrated) {
  if (!calibrated && !c.legacy())
    throw silo::CaseError("command line", c.target.empty() ? "--model" : "--target", "needs --calibrated");
  if (c.target.empty() && !c.model.empty()) c.target = "cells";
  if (c.target == "cells" && c.model.empty())
    throw silo::CaseError("command line", "--target", "cells needs --model (the model to calibrate)");
  const auto& models = silo::cell_calibration_models();
  if (!c.model.empty() && std::find(models.begin(), models.end(), c.model) == models.end())
    throw silo::CaseError("command line", "--model", "'" + c.model + "' is not a model (" + silo::rheology_model_list() + ")");
}

nlohmann::json AppliedCalibration::identity() const {
  return {{"target", target}, {"model", model}, {"parameters", parameters}};
}

silo::Case AppliedCalibration::applied_to(const silo::Case& c) const {
  silo::Case out = c;
  silo::apply_case_values(out, parameters, source);
  return out;
}

nlohmann::json AppliedCalibration::summary_note(const silo::Case& applied) const {
  nlohmann::json j = {{"source", source},          {"target", target},
                      {"model", model},            {"parameters", parameters},
                      {"mu_s", applied.rheology.mu_s}, {"mu_2", applied.rheology.mu_2},
                      {"I0", applied.rheology.I0}, {"calibration", note}};
  if (!ok) j["failed"] = message;
  return j;
}

AppliedCalibration legacy_calibration(const SharedCalibration& cal, const std::string& source) {
  AppliedCalibration a;
  a.target = "cells";
  a.model = "mu_of_I (calibration/)";
  a.source = source;
  a.parameters = {{"rheology.mu_s", cal.mu_s}, {"rheology.mu_2", cal.mu_2}, {"rheology.I0", cal.I0}};
  a.note = cal.note;
  return a;
}

AppliedCalibration calibrate_as_chosen(const fs::path& dir, const std::vector<fs::path>& point_dirs,
                                       const CalibrationChoice& choice, const silo::CalibrationOptions& cells,
                                       const Session& s) {
  if (choice.target == "cells") return cell_calibration(dir, point_dirs, choice, cells, s);
  DischargeArgs args;
  args.dir = dir.string();
  args.model = choice.model;
  const DischargeOutcome d = calibrate_discharge_in(args, s);
  AppliedCalibration a;
  a.target = "discharge";
  a.model = d.model;
  a.source = "the " + d.model + " discharge calibration " + d.dir.string() + " (m_f of " +
             std::to_string(point_dirs.size()) + " point(s))";
  a.ok = d.status == 0;
  a.message = d.message;
  a.parameters = d.parameters;
  if (s.rank == 0 && fs::exists(d.dir / "discharge.json")) a.note = silo::read_json_file(d.dir / "discharge.json");
  return a;
}

}  // namespace siloapp
