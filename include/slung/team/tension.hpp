#pragma once
// Tension histories of the team planner, seed Section 3.3 (Problem 3):
//   T_1 from the load equation (3.20)-(3.21) -> safe flight sectors (3.22)-(3.26) with vertex
//   expansion and the convexity pass of Algorithm 6 -> Algorithm 5 sampling initialization
//   (centres: shifted start formation, or fitted to the sectors) -> relative safe flight sectors
//   for the separation (planes, or the seed's (3.27)-(3.31)) -> tension SOCP (Problem 3) with
//   Clarabel; on an infeasible SOCP a multi-start over the centres / relative-sector form.
// Derivation, conventions and the deviations from the seed: docs/team_tension.md.
//
// Conventions: T_i is the force cable i applies to the load (docs/team_flatness.md), vehicle i
// sits at x_L + l T_i/|T_i|. Vehicle indices are 0-based in code: index 0 is the seed's
// "first multirotor" whose tension is not a decision variable.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "slung/bernstein/bernstein.hpp"
#include "slung/core/scenario.hpp"
#include "slung/core/status.hpp"
#include "slung/core/types.hpp"
#include "slung/map/point_map.hpp"
#include "slung/team/convex.hpp"
#include "slung/team/load_trajectory.hpp"

namespace slung::team {

enum class CentreFit { Never, Retry, Always };
/// Relative safe flight sectors: Planes = per pair a plane through the load separating the two
/// cables by theta_sep / 2 each (any n); Sphere = the seed's (3.27)-(3.31), the relative tension
/// T_a - T_b outside the sphere of radius delta_RSFS around 0, linearized along its mean
/// direction; Auto = Sphere for 3 vehicles, Planes otherwise (docs/team_tension.md).
enum class RelativeSectorForm { Planes, Sphere, Auto };

struct TensionSettings {
  int degree = 7;                   // d_T, seed (3.7)
  int cost_order = 4;               // eta_T: minimise int |T_i^(4)|^2 dt, seed (3.5)
  int continuity_order = 3;         // T_i^(0..3) continuous at the joints
  int boundary_order = 3;           // T_i^(0..3) fixed at start and goal (formation at rest)
  // Algorithm 5
  int samples = 20000;              // n_sample
  double waypoint_weight = 20.0;    // w of the soft waypoints (3.15) applied to tensions
  double c_distance = 0.5;          // sampling radius = c_distance * clearance of the centre
  double min_sampling_radius = 0.05;  // [m]
  double max_sampling_radius = 0.25;  // [m] small: [T_min, T_max] is narrow (docs/team_tension.md)
  double z_sampling_radius = 0.05;    // [m] epsilon_z
  double check_dt = 0.1;            // [s] collision-check step of the samples
  bool require_feasible_initialization = false;  // true: no collision-free sample -> Infeasible
  // Sampling centres: the seed's shifted start offsets (Fig. 3.5(a)), or the start formation
  // rotated / tilted per joint to fit the sectors (Viterbi over a (dpsi, beta) grid). Retry: the
  // fitted centres are used when Problem 3 is infeasible around the shifted ones.
  CentreFit centre_fit = CentreFit::Retry;
  bool tilt_with_acceleration = false;
  bool fixed_direction_reference = true;  // before the rigid one: the formation's directions kept,
                                    // the magnitudes shared so that they carry the load's inertia
  // After those: the formation stretched along the load's horizontal velocity and narrowed
  // across it (across x s, along x 1/s, blended in with the speed), for passages narrower than
  // the regular formation; one reference per factor, tried in order (empty: none).
  std::vector<double> stretch_factors = {0.7, 0.5};
  // Last: the team in file along the load's velocity (alternating a little across it where a
  // straight file is too short for the separation), for windows barely wider than one vehicle.
  bool file_reference = true;
  double file_angle_margin = 0.035; // [rad] the file's pairwise angles above theta_sep
  bool rigid_reference = true;      // no feasible sample: linearize Problem 3 around the start
                                    // formation carried rigidly along the load (docs/team_tension.md)  // centres: the formation rotated so that its axis follows
                                    // a_L + g at each joint (the team shares the load's inertia)
  double fit_sector_margin = 0.01;  // [rad] angular margin of the fitted directions inside a sector
  double fit_margin_factor = 1.0;   // tension/separation margins of the fit, relative to the SOCP's
  double fit_azimuth_step = 0.0872664625997165;  // [rad] (5 deg) rotation grid of the fit
  // Safe flight sectors
  int sector_vertices = 8;          // n_nu
  // Safe flight sectors per equal part of each segment (the obstacles relative to the load over
  // that part only), imposed on the part's control points (de Casteljau subdivision): a load that
  // moves 1 m in a segment past an obstacle no longer needs one direction free for all of it.
  int sector_pieces = 2;
  // Per-vehicle sectors (docs/team_tension.md): each vehicle's tension in a segment is kept in
  // the convex cone cut from the star-shaped sector (before Algorithm 6) by the wedges around its
  // reference azimuth, +-sector_window (0 = auto: pi/n + 15 deg, below 90 deg). false: the seed's
  // one convex sector (Algorithm 6 over the full circle) shared by every vehicle.
  bool per_vehicle_sectors = true;
  double sector_window = 0.0;       // [rad] half-width of a vehicle's azimuth window
  // A third per-vehicle choice (with per_vehicle_sectors): the free cone grown around the
  // vehicle's reference direction from the obstacle caps themselves (free_cone below), cut by the
  // window of the beta_min star; it represents the thin band of free directions a window or a
  // passage leaves, which the 45 deg wedges of the star cannot.
  bool free_cones = true;
  int free_cone_max_planes = 24;    // more planes than this: the candidate is dropped
  double sector_dbeta = 0.0349065850398866;  // [rad] Delta beta (2 deg) of expansion/shrinking
  double sector_time_step = 0.05;   // [s] time step of the relative obstacle set X_O^k (3.22);
                                    // half the load displacement per step is added as slack
  double point_spacing = 0.05;      // [m] obstacle surface sampling
  double clearance_margin = 0.05;   // [m] added to vehicle and cable radii
  // Constraint margins (the dense checker tests the exact limits)
  double separation_margin = 0.02;  // [m] added to min_separation (0.05 before: measured, 0.02
                                    // with tension_margin 1 % lets the team shrink through 1.4 m)
  bool separation_cones = false;    // true: every relative sector as the cone s |T| <= n . T.
                                    // false: the linear sufficient form n . T >= s T_max where the
                                    // initialization has slack (see linear_separation_slack)
  RelativeSectorForm relative_form = RelativeSectorForm::Planes;
  bool retry_seed_relative_sectors = true;  // 3 vehicles, Planes: when every attempt above leaves
                                    // Problem 3 infeasible, one more with the seed's Sphere form
                                    // around the shifted start formation
  // Plane-form relative sectors per equal part of each segment (de Casteljau subdivision of the
  // tension control points): each part gets its own plane, so a formation that turns or tilts
  // within a segment keeps its neighbours apart (docs/team_tension.md).
  int relative_pieces = 1;
  double linear_separation_slack = 0.75;  // linear form when s T_max <= slack * min_j n . c_j(init)
  bool max_margin_linearization = true;  // lower-bound direction and relative-sector planes: the
                                    // max-min plane of the initialization's control points (false:
                                    // from the mean directions, the seed's (3.30))
  double tension_margin = 0.01;     // relative (was 2 %): T in [T_min (1 + m), T_max (1 - m)]
  // Sequential elastic passes when Problem 3 is infeasible around the initialization: the elastic
  // copy (every inequality group relaxed by a penalized slack) names what blocks and gives the
  // next linearization point; the real problem is solved once the relaxation is below tolerance.
  // T_1 (from the load equation) carries the load's acceleration control polygon, which is loose
  // around the curve: its constraints are imposed on the control points of this many equal
  // sub-intervals of every segment (de Casteljau subdivision; still sufficient for the curve).
  int first_tension_pieces = 1;
  int sequential_passes = 8;        // with the free cones and the file reference, re-linearizing
                                    // around the elastic solution solves windows (measured:
                                    // docs/team_benchmark.md; 8 since session 14, 4 before: a pass
                                    // runs only after the previous one left slack, so more passes
                                    // only add solutions); 1 = diagnosis only
  double elastic_weight = 100.0;    // [1/N] slack penalty, relative to the cost normalized by the
                                    // initialization's cost
  double elastic_tolerance = 1e-4;  // [N] total slack counted as none
  bool always_diagnose = false;     // run the elastic copy also when Problem 3 solved (tests)
  double regularization = 1e-6;     // eps/max|H| of the proximal term eps |c - c_eq|^2 that makes
                                    // Problem 3 well conditioned (c_eq: optimum of the equalities
                                    // alone, so the solution is unchanged when no inequality is active)
  // Problem 3's sector planes and tension bounds as lazy rows (docs/team_tension.md, "Lazy
  // rows"): a plane
  // whose angular margin at the linearization's reference is above lazy_sector_margin (sine) is
  // left out of the solve and added back when the solution violates it; the returned solution
  // satisfies every plane (it solves the full problem: the reduced one is a relaxation). A
  // reduced problem that is infeasible proves the full one infeasible. false: all rows at once.
  bool lazy_sector_rows = true;
  double lazy_sector_margin = 0.25;
  double lazy_relative_margin = 0.15;  // the relative-sector rows likewise (sine); at 0.25 they were
                                       // all kept on the examples (a regular formation's margin is
                                       // about 0.16), at 0.15 half are left out with no extra round:
                                       // team_cluttered's Problem 3 solves in ~31 ms instead of ~41
  double lazy_bound_margin = 0.2;   // the tension bounds likewise, when a constraint point of the
                                    // reference keeps them by more than this share of the range
  int lazy_max_rounds = 4;          // re-solves that add violated rows; then all rows at once
  int threads = 0;                  // 0 = hardware concurrency (sampling, Problem 3's
                                    // linearization points two at a time)
  // When Algorithm 5 has no feasible sample: its result is Problem 3's first linearization point
  // (false), or the fixed-direction reference is, before it (true; plan_team sets it for large
  // teams, whose Problem 3 around the sampling centres is almost never feasible).
  bool references_first = false;
  std::uint64_t seed = 1;
  ConvexSettings socp = default_socp_settings();
  static ConvexSettings default_socp_settings() {
    ConvexSettings c;
    c.tol_gap_abs = 1e-12;  // the objective is small in SI units: let the relative gap decide
    c.tol_gap_rel = 1e-6;   // tensions to ~1e-6 relative: far below the checker's tolerances
    c.tol_feas = 1e-7;
    c.presolve = false;     // measured: presolve and equilibration cost more than they save here
    c.equilibrate = false;  // (team_cluttered: 75 ms -> 40 ms, same solution)
    c.refine_max_iter = 0;  // measured: same iterations, same successes on 120 generated scenes,
                            // Problem 3 1.7x faster (team_cluttered 91 -> 52 ms); the dense
                            // checker verifies every answer
    return c;
  }
};

/// Everything the tension stage needs (no scenario parsing here).
/// The map's hooks of the tension stage (src/team/map_points.cpp): whether a vehicle at x and its
/// cable from the load at xL keep their radii from the map; and the map's points inside [lo, hi]
/// thinned to one per cube of `spacing`, appended to `out` (the sectors' obstacle points).
bool map_clear(const map::PointMap& m, const Vec3& xL, const Vec3& x, double vehicle_radius, double cable_radius);
void append_map_points(const map::PointMap& m, double spacing, const Vec3& lo, const Vec3& hi, std::vector<Vec3>& out);
/// The obstacles the tension stage needs for this load path: all of sc's on small scenes, else
/// those within l + r_M + 3 m of the path (team/map.hpp, obstacles_near_path).
std::vector<Obstacle> near_load_path_obstacles(const Scenario& sc, const bernstein::PiecewiseBernstein& load);

struct TensionInput {
  bernstein::PiecewiseBernstein load;  // x_L(t), dim 3 (degree d_L >= 2)
  int vehicles = 3;
  double load_mass = 0.976;         // [kg]
  double gravity = kDefaultGravity; // [m/s^2]
  double cable_length = 1.0;        // [m]
  double vehicle_radius = 0.2;      // [m]
  double cable_radius = 0.02;       // [m]
  double load_radius = 0.1;         // [m]
  double min_separation = 0.6;      // [m] between vehicle centres
  TeamBounds bounds;                // T_min, T_max, beta_min, beta_max
  std::vector<Vec3> start_tension;  // [N] T_i at t = 0 (at rest), one per vehicle
  std::vector<Vec3> goal_tension;   // [N] T_i at t_f (at rest)
  std::vector<Obstacle> obstacles;
  std::shared_ptr<const map::PointMap> map;  // the scenario's map (null: none), docs/maps.md
  WorldParams world;                // side walls and ceiling (when bounded) also limit the sectors
};

/// Shared safe flight sector of one segment: the convex polyhedral cone spanned by the
/// vertices (unit directions from the load; vehicle at l * direction), star-shaped around e3.
struct SafeFlightSector {
  int segment = 0;
  double t0 = 0.0, t1 = 0.0;        // [s]
  std::vector<double> alpha;        // [rad] azimuth of each vertex
  std::vector<double> beta;         // [rad] elevation of each vertex
  std::vector<Vec3> vertices;       // unit vectors nu_gamma, (3.23)
  std::vector<Vec3> normals;        // h_gamma = nu_gamma x nu_gamma+1 / |.|, (3.24), inward
  std::vector<double> star_beta;    // [rad] elevations of the star-shaped sector before Algorithm 6
  std::vector<Vec3> star_normals;   // its face normals (wedge gamma: azimuths alpha_gamma..alpha_gamma+1)
  bool free_space = false;          // no obstacle within reach of the team in this segment: the
                                    // SOCP skips the (redundant) sector constraints
  bool contains(const Vec3& direction, double tol = 0.0) const;  // h . d >= -tol for all faces
  bool convex() const;              // every vertex outside the plane of its neighbours
  /// Inward normals of a convex cone inside the star-shaped sector: the faces of the wedges that
  /// overlap azimuths [azimuth - half_width, azimuth + half_width] and the two vertical planes
  /// bounding them (half_width is reduced so that the wedges span less than pi). Every direction
  /// in the cone lies in one of those wedges above its face, so the cone is free.
  std::vector<Vec3> window(double azimuth, double half_width) const;
  /// True when direction lies in the star-shaped sector (above the face of its wedge).
  bool star_contains(const Vec3& direction, double margin = 0.0) const;
};

/// Relative safe flight sector of a pair (a, b) in segment k: q_a . n >= s and q_b . n <= -s,
/// with s = sin(theta_sep / 2), so the angle between the cables is >= theta_sep and the
/// vehicles are >= 2 l sin(theta_sep / 2) apart. Imposed as the second-order cones
/// s |T| <= +-n . T on the control points.
struct RelativeSector {
  int segment = 0;
  int a = 0, b = 1;                 // vehicle indices (0-based)
  Vec3 normal = Vec3::UnitX();      // unit, from b toward a (sphere form: h of (3.30) for T_a - T_b)
  double sine = 0.0;                // s
  double u0 = 0.0, u1 = 1.0;        // the part of the segment (plane form: relative_pieces per segment)
  bool sphere = false;              // seed form (3.31): h . (T_a - T_b) >= delta on the control points
  double delta = 0.0;               // [N] delta_RSFS (sphere form)
};

/// Where the elastic copy of Problem 3 had to relax the constraints (the largest slack group).
struct ElasticDiagnosis {
  bool ran = false;                 // an elastic pass ran (Problem 3 was infeasible)
  bool solved = false;              // the elastic copy solved (it is always feasible)
  double total_slack = 0.0;         // [N] sum over all groups
  double max_slack = 0.0;           // [N] the largest group's
  std::string family;               // "tension lower bound" | "tension upper bound" |
                                    // "safe flight sector" | "relative safe flight sector" | ...
  int segment = -1;
  int vehicle_a = -1, vehicle_b = -1;  // 0-based; vehicle_b = -1 for single-vehicle families
  std::string describe() const;
};

enum class TensionStage { None, Sampling, Sectors, Socp };
/// "none" | "tension_sampling" | "tension_sectors" | "tension_socp"
const char* to_string(TensionStage s);

struct TensionTimings {
  double sampling_ms = 0.0;         // Algorithm 5 incl. KKT factorization
  double sectors_ms = 0.0;          // SFS (expansion + Algorithm 6) and RSFS
  double socp_ms = 0.0;             // Problem 3 build + Clarabel
  double total_ms = 0.0;
};

struct TensionResult {
  Status status = Status::Infeasible;
  TensionStage failed_stage = TensionStage::None;
  std::string message;
  /// T_i(t) for every vehicle, dim 3. tensions[0] (first vehicle, (3.20)) has degree
  /// max(d_L - 2, d_T); the others degree d_T. Valid when Solved.
  std::vector<bernstein::PiecewiseBernstein> tensions;
  std::vector<bernstein::PiecewiseBernstein> initial;  // best sample of Algorithm 5 (same layout)
  bool initial_feasible = false;
  bool centres_fitted = false;      // Algorithm 5 sampled around the sector-fitted formation
  int attempts = 1;                 // Problem 3 attempts (multi-start on infeasibility)
  int socp_passes = 0;              // SOCP solves in all (real and elastic)
  int lazy_rounds = 0;              // re-solves that added violated sector rows back
  int sector_rows = 0, sector_rows_kept = 0;  // of the last real solve: lazy-capable rows (sector planes,
                                              // bound points x 2) and those imposed
  ElasticDiagnosis diagnosis;       // of the last elastic pass (solved = false if none ran)
  int samples = 0;
  int improving_samples = 0;        // candidates that passed the cost filter and were checked
  double initial_cost = 0.0;        // J_T = 1/2 sum_{i>=2} int |T_i^(4)|^2 dt of the initialization
  double cost = 0.0;                // same for the result
  std::vector<SafeFlightSector> sectors;    // one per part of a segment (sector_pieces per segment,
                                            // index segment * sector_pieces + part)
  std::vector<RelativeSector> relative;     // per segment and pair
  double separation_angle = 0.0;    // [rad] theta_sep used by the relative sectors
  double relative_sphere_radius = 0.0;  // [N] delta_RSFS when the seed's form was used, else 0
  ConvexResult socp;
  TensionTimings timing;
  bool ok() const { return status == Status::Solved; }
};

/// Plans the tension histories for a solved load trajectory. Throws InvalidInput for
/// inconsistent input (sizes, non-positive parameters, d_L < 2).
TensionResult plan_tensions(const TensionInput& input, const TensionSettings& settings = {});

// ---- building blocks (exposed for tests and the viewer) ---------------------------------------

/// Default formation: vehicle i at azimuth heading + 2 pi i / n with cable elevation
/// `elevation`, equal shares of the load weight: T_i = m_L g / (n sin(elevation)) q_i.
std::vector<Vec3> formation_tensions(int vehicles, double load_mass, double gravity, double elevation,
                                     double heading);
/// Elevation of the default formation: the tension magnitude is the midpoint of
/// [T_min, T_max], i.e. sin(beta_0) = m_L g / (n (T_min + T_max) / 2), clamped to
/// [beta_min, beta_max].
double formation_elevation(const TeamBounds& bounds, double load_mass, double gravity);

/// Control points of T_1 on one segment, seed (3.21):
///   c_1 = m_L D2 c_L + m_L g e3 - E sum_{i>=2} c_i
/// with D2 the second-derivative matrix of the load (degree d_L -> d_L - 2) and E the degree
/// elevation d_T -> max(d_L - 2, d_T). load_cp: (d_L+1) x 3, sum_cp: (d_T+1) x 3.
Eigen::MatrixXd first_tension_control_points(const Eigen::MatrixXd& load_cp, const Eigen::MatrixXd& sum_cp,
                                             double load_mass, double gravity, double segment_duration);

/// Relative obstacle set of (3.22) with the clearance each point needs, for one segment.
struct SectorObstacles {
  std::vector<Vec3> direction;      // unit p / |p|, p = obstacle point - x_L(t)
  std::vector<double> angle;        // [rad] angular radius around `direction` that a vehicle
                                    // direction must avoid (vehicle sphere and cable)
};
/// Obstacle surface points sampled with `spacing`, clipped to z_lo..z_hi and to the horizontal
/// region [xy_lo, xy_hi] (the part an obstacle has near the load path; boxes are cut, cylinders
/// and ellipsoids outside it skipped, ellipsoids sampled only on the latitudes inside the slab).
/// Throws InvalidInput naming the obstacle when even that part needs more than
/// kMaxSurfacePoints points.
inline constexpr std::size_t kMaxSurfacePoints = 4'000'000;
std::vector<Vec3> obstacle_surface_points(const std::vector<Obstacle>& obstacles, double spacing, double z_lo,
                                          double z_hi, const Eigen::Vector2d& xy_lo = Eigen::Vector2d::Constant(-1e9),
                                          const Eigen::Vector2d& xy_hi = Eigen::Vector2d::Constant(1e9));
/// The points from index `first_ball` on are balls of radius `ball_radius` (the map's, docs/maps.md):
/// their clearances (vehicle sphere and cable) grow by it. The others are points.
SectorObstacles relative_obstacles(const std::vector<Vec3>& points, const bernstein::PiecewiseBernstein& load,
                                   double t0, double t1, const TensionInput& input, const TensionSettings& settings,
                                   std::size_t first_ball = static_cast<std::size_t>(-1), double ball_radius = 0.0);
/// Vertex expansion (3.23) + Algorithm 6 (corrected). Returns false when even the narrowest
/// cone around e3 collides.
bool build_safe_flight_sector(const SectorObstacles& obstacles, int vertices, double beta_min, double dbeta,
                              SafeFlightSector& sector);
/// Algorithm 6 on an existing sector: raises the lower neighbour of every reflex vertex by
/// dbeta until the cone is convex; recomputes vertices and normals.
void make_sector_convex(SafeFlightSector& sector, double dbeta);
/// Free cone around the unit direction `around`: planes through the load, each tangent to the
/// nearest obstacle cap (direction, angular radius) not excluded by an earlier plane, on the side
/// of `around` (greedy, like a safe flight corridor in direction space). Every direction q with
/// h . q >= 0 for all returned normals h is at least its angular radius from every obstacle
/// direction. Returns false (normals unspecified) when more than max_planes are needed.
bool free_cone(const SectorObstacles& obstacles, const Vec3& around, int max_planes, std::vector<Vec3>& normals);
/// True when no obstacle direction is within its angular radius of the (star-shaped) sector.
bool sector_free(const SafeFlightSector& sector, const SectorObstacles& obstacles);

}  // namespace slung::team
