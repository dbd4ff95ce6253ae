// `metrobot acoustic`: measurement meshes and simulated microphone campaigns.
#include "cmd_acoustic.hpp"

#include <cmath>
#include <cstdio>
#include <memory>

#include "metrobot/core/exit_codes.hpp"
#include "metrobot/jobs/acoustic_jobs.hpp"

using namespace metrobot;

std::vector<CommandHook> add_acoustic_commands(CLI::App& app) {
  auto* ac = app.add_subcommand("acoustic", "acoustic measurement meshes, simulated measurements, field reconstruction");
  ac->require_subcommand(1);
  std::vector<CommandHook> hooks;

  auto* mesh = ac->add_subcommand("mesh", "measurement meshes");
  mesh->require_subcommand(1);
  {
    auto job = std::make_shared<jobs::AcousticMeshSphereJob>();
    auto* sph = mesh->add_subcommand("sphere", "geodesic sphere (subdivided icosahedron) and its measurement points");
    sph->add_option("--diameter", job->diameter_m, "sphere diameter, m")->required();
    sph->add_option("--resolution", job->resolution_m, "target mean edge length, m")->required();
    sph->add_option("--elements", job->elements, "P0 (measure at triangle centroids on the sphere) or P1 (vertices)")
        ->capture_default_str();
    sph->add_option("--center", job->center, "sphere centre x,y,z in the robot base frame, m")->capture_default_str();
    sph->add_option("--output", job->output, "mesh file: .msh (Gmsh 2.2), .ply or .mesh (Medit)")->required();
    CommandHook h;
    h.command = sph;
    h.run = [job]() {
      auto j = jobs::run_acoustic_mesh_sphere(*job);
      std::printf("geodesic sphere D = %g m, frequency %d: %zu vertices, %zu triangles, edge mean %.4f m (min %.4f, "
                  "max %.4f); %zu %s measurement points\n",
                  j["diameter_m"].get<double>(), j["frequency"].get<int>(), j["vertices"].get<size_t>(),
                  j["triangles"].get<size_t>(), j["edge_mean_m"].get<double>(), j["edge_min_m"].get<double>(),
                  j["edge_max_m"].get<double>(), j["points"].get<size_t>(), j["elements"].get<std::string>().c_str());
      std::printf("wrote %s, %s\n", j["mesh"].get<std::string>().c_str(), j["points_file"].get<std::string>().c_str());
      return 0;
    };
    hooks.push_back(h);
  }
  {
    auto job = std::make_shared<jobs::AcousticSimulateJob>();
    auto* sim = ac->add_subcommand("simulate", "simulated microphone measurements of analytic sources on a mesh");
    sim->add_option("--mesh", job->mesh, "measurement mesh (.msh, .ply or .mesh, m, robot base frame); or --points");
    sim->add_option("--points", job->points,
                    "instead of a mesh: CSV x,y,z (m, robot base frame), e.g. the targets of a prediction (the "
                    "analytic reference there)");
    sim->add_option("--elements", job->elements,
                    "P0 (triangle centroids) or P1 (vertices) (default: what the mesh file records, written by "
                    "`acoustic mesh`; else P0)");
    sim->add_option("--source", job->source,
                    "monopole:x,y,z[,amp] | dipole:x,y,z,nx,ny,nz,d[,amp] | pointdipole:x,y,z,nx,ny,nz[,amp] | "
                    "sphere:x,y,z,a,u, joined with +")
        ->required();
    sim->add_option("--frequencies", job->frequencies, "Hz: 500,1000 or 100:100:1000")->required();
    sim->add_option("--sigma-position", job->sigma_position_m,
                    "microphone position noise, standard deviation per axis, m (optional; default 0: exact positions)")
        ->capture_default_str();
    sim->add_option("--sigma-measure", job->sigma_measure,
                    "relative pressure noise, standard deviation as a fraction of |P| (0.05 = 5 %; optional; default "
                    "0: noise-free)")
        ->capture_default_str();
    sim->add_flag("--biased-noise", job->biased_noise, "biased model P (1 + e_a) exp(i e_phi) (amplitude and phase errors; the mean shrinks) instead of circular noise");
    sim->add_option("--biased-phase-sigma", job->biased_phase_sigma_rad,
                    "phase sigma of the biased model, rad (default: --sigma-measure)");
    sim->add_option("--sound-speed", job->sound_speed_m_s, "m/s")->capture_default_str();
    sim->add_option("--density", job->density_kg_m3, "kg/m^3")->capture_default_str();
    sim->add_option("--seed", job->seed, "random seed")->capture_default_str();
    sim->add_option("--output", job->output, "CSV x,y,z,frequency,re,im (provenance in OUTPUT.json beside it: the .csv extension replaced)")->required();
    CommandHook h;
    h.command = sim;
    h.run = [job]() {
      auto j = jobs::run_acoustic_simulate(*job);
      std::printf("simulated %zu points x %zu frequencies = %zu rows (%s, seed %lu, %s noise, mean factor %.6f); wrote "
                  "%s and its .json\n",
                  j["points"].get<size_t>(), j["frequencies_hz"].size(), j["rows"].get<size_t>(),
                  j.value("elements", std::string("points file")).c_str(), j["seed"].get<unsigned long>(),
                  job->biased_noise ? "biased" : "unbiased", j["noise"]["mean_factor"].get<double>(),
                  job->output.c_str());
      return 0;
    };
    hooks.push_back(h);
  }
  {
    auto job = std::make_shared<jobs::AcousticPredictJob>();
    auto* pr = ac->add_subcommand("predict", "reconstruct the radiated field from measurements and predict it at targets");
    pr->add_option("--measurements", job->measurements, "CSV x,y,z,frequency,re,im (every frequency is reconstructed)")
        ->required();
    pr->add_option("--targets", job->targets, "CSV x,y,z (m)")->required();
    pr->add_option("--method", job->method,
                   "expansion | equivalent-sources | bem-cl (combined layer) | bem-sl (single layer; fails at interior "
                   "eigenfrequencies)")
        ->capture_default_str();
    pr->add_option("--mesh", job->mesh, "measurement mesh = BEM surface (.msh, .ply or .mesh); required for bem-*");
    pr->add_option("--elements", job->elements,
                   "bem-*: P0 (collocation at element centroids) or P1 (vertices) (default: what the mesh file "
                   "records; else P0)");
    pr->add_option("--geometry", job->geometry,
                   "bem-*: auto | sphere (exact) | curved (PN triangles) | flat; auto: sphere when the vertices lie "
                   "on one, else curved, and flat when the P0 measurements lie at the flat triangles' centroids")
        ->capture_default_str();
    pr->add_option("--match-tolerance", job->match_tolerance_m,
                   "bem-*: measurement position to collocation point tolerance, m")
        ->capture_default_str();
    pr->add_option("--eta", job->eta, "bem-cl: coupling eta, 1/m (default: k)");
    pr->add_option("--tikhonov", job->tikhonov,
                   "bem-*: Tikhonov lambda relative to s_1 instead of a plain solve (0: plain; small problems)")
        ->capture_default_str();
    pr->add_option("--quadrature-tolerance", job->quadrature_tolerance,
                   "bem-*: relative error target of each element integral")
        ->capture_default_str();
    pr->add_option("--gmres-tolerance", job->gmres_tolerance, "bem-*: GMRES relative residual")->capture_default_str();
    pr->add_option("--lu-max-unknowns", job->lu_max_unknowns, "bem-*: dense LU up to this size, GMRES above (< 0: 300 for bem-cl, 1500 for bem-sl)")
        ->capture_default_str();
    pr->add_option("--threads", job->threads, "bem-*: assembly / matvec threads")->capture_default_str();
    pr->add_option("--center", job->center, "expansion / retraction centre x,y,z, m (default: fitted sphere centre)");
    pr->add_option("--order", job->order,
                   "spherical-wave expansion order N (default ceil(k r_src) + 3 from the source region)");
    pr->add_option("--source-radius", job->source_radius_m,
                   "radius of the source region about the centre, m (default: estimated per frequency from the data, "
                   "the smallest order ceil(k r) + 3 within 5 % of the least-squares GCV minimum); predictions "
                   "inside it are marked invalid");
    pr->add_option("--retraction", job->retraction,
                   "equivalent sources at c + retraction (x - c), 0 < retraction < 1 (default: automatic, two shells "
                   "of radius N/k and 0.8 N/k about the source region)");
    pr->add_option("--regularisation", job->regularisation, "gcv | lcurve | none | fixed:LAMBDA (relative to s_1)")
        ->capture_default_str();
    pr->add_option("--sound-speed", job->sound_speed_m_s, "m/s")->capture_default_str();
    pr->add_option("--density", job->density_kg_m3, "kg/m^3")->capture_default_str();
    pr->add_option("--output", job->output, "CSV x,y,z,frequency,re,im at the targets (sidecar OUTPUT.json beside it: the .csv extension replaced; per-target validity, reliability)")->required();
    CommandHook h;
    h.command = pr;
    h.run = [job]() {
      auto j = jobs::run_acoustic_predict(*job);
      for (const auto& e : j["frequencies"]) {
        const double cond = e["condition_number"].is_number() ? e["condition_number"].get<double>() : INFINITY;
        if (e.contains("solver"))
          std::printf("%10.2f Hz: %zu unknowns, %s, %d iterations, residual %.3e, cond ~%.3e, assembly %.2f s, "
                      "solve %.2f s\n",
                      e["frequency_hz"].get<double>(), e["unknowns"].get<size_t>(),
                      e["solver"].get<std::string>().c_str(), e["iterations"].get<int>(),
                      e["residual_relative"].get<double>(), cond, e["assembly_s"].get<double>(),
                      e["solve_s"].get<double>());
        else
          std::printf("%10.2f Hz: %zu unknowns, source radius %.3f m (%s), lambda %.3e, dof %.1f, residual %.3e, "
                      "cond %.3e\n",
                      e["frequency_hz"].get<double>(), e["unknowns"].get<size_t>(), e["source_radius_m"].get<double>(),
                      e["source_radius_rule"].get<std::string>().rfind("given", 0) == 0 ? "given" : "estimated",
                      e["lambda"].get<double>(), e["effective_dof"].get<double>(), e["residual_relative"].get<double>(),
                      cond);
      }
      std::printf("%s: wrote %zu rows to %s and its .json\n", j["method"].get<std::string>().c_str(),
                  j["rows"].get<size_t>(), job->output.c_str());
      if (!j.value("reliable", true)) {
        std::printf("NOT RELIABLE (exit %d): see reliability_issues in the .json\n", exit_code::kUnreliable);
        return exit_code::kUnreliable;
      }
      return 0;
    };
    hooks.push_back(h);
  }
  {
    auto job = std::make_shared<jobs::AcousticEvaluateJob>();
    auto* ev = ac->add_subcommand("evaluate", "error of predicted pressures against reference pressures");
    ev->add_option("--predicted", job->predicted, "CSV x,y,z,frequency,re,im")->required();
    ev->add_option("--reference", job->reference, "CSV x,y,z,frequency,re,im")->required();
    ev->add_option("--tolerance", job->tolerance_m, "position match tolerance, m")->capture_default_str();
    ev->add_option("--output", job->output, "optional JSON report");
    CommandHook h;
    h.command = ev;
    h.run = [job]() {
      auto j = jobs::run_acoustic_evaluate(*job);
      std::printf("%12s %8s %14s %14s %14s\n", "frequency_hz", "points", "rel_l2_error", "max_error_pa", "max_err_rel");
      for (const auto& e : j["frequencies"])
        std::printf("%12.3f %8zu %14.6e %14.6e %14.6e\n", e["frequency_hz"].get<double>(), e["points"].get<size_t>(),
                    e["relative_l2_error"].get<double>(), e["max_error_pa"].get<double>(),
                    e["max_error_relative"].get<double>());
      std::printf("all frequencies: relative L2 error %.6e\n", j["relative_l2_error"].get<double>());
      return 0;
    };
    hooks.push_back(h);
  }
  return hooks;
}
