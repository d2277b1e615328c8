#include "app/dense_pack_run.hpp"

#include "cases/case_library.hpp"
#include "core/model/errors.hpp"

namespace qusi::app {

DensePackRun run_dense_pack(const verification::DensePackRow& row,
                            std::optional<double> cap_time_s) {
  std::optional<cases::CaseConfig> config = cases::find_case(row.case_name);
  if (!config) {
    throw InputError(std::string(row.case_name) +
                     ": no shipped case of that name (qusi list cases)");
  }
  if (cap_time_s) config->params.collision.cap_time_s = *cap_time_s;
  RunOptions opt;
  opt.write_output = false;
  opt.t_end_s = row.t_end_s;
  opt.integrator = std::string(row.integrator);
  DensePackRun r;
  r.summary = run_case(*config, opt);
  const RunSummary& s = r.summary;
  verification::DensePackFigures& f = r.figures;
  const auto channel = [&](model::Channel c) { return s.final.channels_J[static_cast<int>(c)]; };
  f.residual_fraction = s.residual_fraction;
  f.kinetic_J = s.final.kinetic_J;
  f.inputs_J = s.final.inputs_J();
  f.losses_J = s.final.losses_J();
  f.initial_total_J = s.initial.total_J();
  f.friction_loss_J = channel(model::Channel::friction_loss);
  f.damage_loss_J = s.final.damage_loss_J;
  f.prescribed_work_J = channel(model::Channel::prescribed_work);
  if (s.bonds_initial > 0) {
    f.bonds_failed_fraction =
        static_cast<double>(s.bonds_initial - s.bonds_final) / s.bonds_initial;
  }
  f.mean_overlap_fraction = s.mean_overlap_fraction;
  f.max_overlap_fraction = s.max_overlap_fraction;
  f.live_dt_limit_s = s.live_dt_limit_s;
  f.warnings = s.warnings;
  return r;
}

}  // namespace qusi::app
