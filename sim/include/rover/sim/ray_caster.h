// Fast ray casting against a MuJoCo scene, with the answers of MuJoCo 2.2.2's own `mj_ray` /
// `mj_rayHfield` (same hit or miss, the same distance up to rounding, the same geom id).
//
// MuJoCo 2.2.2 tests every cell in the rectangle a ray spans (a few thousand rays/s on a large
// field). `HeightfieldCaster` instead walks the cells the ray's xy-projection crosses, and skips
// empty air with a max-height pyramid (blocks of 8 x 8 cells, 64 x 64, ...): a block the ray
// passes above is skipped, and inside a block the walk starts (or ends) where the ray reaches
// the block's top. Cells are walked conservatively (a ray through an edge or a vertex visits
// every cell that has it), and each cell reached has its two triangles intersected with
// MuJoCo's own arithmetic, so that such rays fall on the same side as in MuJoCo: MuJoCo's
// triangle test has cracks along shared edges, and a single different rounding moves rays
// along the cells' diagonals through or out of them.
//
// MuJoCo 2.2.2's heightfield conventions (learnt from its source, confirmed against the
// library in tests/sim/ray_caster_test.cc), all in the geom's frame:
//   - data[r * ncol + c] is the vertex at x = -size[0] + c * dx, y = -size[1] + r * dy, with
//     dx = 2 size[0] / (ncol - 1), dy = 2 size[1] / (nrow - 1): columns run along +x, rows
//     along +y (row 0 is the -y edge: south, where a north-up raster has its last row);
//   - its height is data * size[2]; the compiler normalises file data to [0, 1];
//   - cell (r, c) is two triangles, (r,c)-(r+1,c+1)-(r,c+1) and (r,c)-(r+1,c+1)-(r+1,c);
//   - the "top box" [-size0, size0] x [-size1, size1] x [0, size2] has side walls: a ray
//     entering a side face below the surface profile along that edge (linear between the edge
//     vertices) hits the wall;
//   - the "base box" below, down to z = -size[3], is solid;
//   - mj_ray sees heightfields (and planes) whatever `geomgroup` says.
// One deliberate difference: on a non-square field (nrow != ncol) 2.2.2 reads the profile of the
// two walls normal to x with a row stride of nrow instead of ncol (the wrong vertices; past the
// end of the data when nrow > ncol). This caster uses the true edge profile, so on such fields
// rays that enter through those two walls can differ from mj_rayHfield; on square fields and
// for every other ray the answers agree.
//
// Both casters copy what they need from mjModel / mjData when built, so they do not refer to
// either afterwards; all casting is const and uses no shared scratch: rays can be split over
// threads freely.
#ifndef ROVER_SIM_RAY_CASTER_H_
#define ROVER_SIM_RAY_CASTER_H_

#include <mujoco/mujoco.h>

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

namespace rover::sim {

// One heightfield geom.
class HeightfieldCaster {
 public:
  // Copies the heightfield of geom `geom_id` and the geom's world pose: from `d` (after
  // mj_forward or mj_kinematics) or, when `d` is null, the pose at qpos0. Throws
  // std::invalid_argument (with the value) when the geom is not a heightfield, has fewer than
  // 2 x 2 samples, a non-positive elevation size or data outside [0, 1].
  HeightfieldCaster(const mjModel* m, const mjData* d, int geom_id);

  // Distance from `origin` along `unit_dir` (world frame) to the first surface mj_rayHfield
  // sees, or -1 when there is none within `max_range_m`. The distance is in units of |unit_dir|,
  // as in MuJoCo. Thread-safe.
  double Cast(const mjtNum origin[3], const mjtNum unit_dir[3], double max_range_m) const;

  // Moves the field to a new world pose (the geom's geom_xpos, geom_xmat).
  void SetPose(const mjtNum xpos[3], const mjtNum xmat[9]);

  int geom_id() const { return geom_id_; }
  int rows() const { return nrow_; }
  int cols() const { return ncol_; }

 private:
  struct Ray;  // one ray in the geom frame and grid units
  // One level of the max-height pyramid: blocks of span x span cells, nu along x (columns),
  // nv along y (rows); zmax[iv * nu + iu] = the highest vertex of the block (m, geom frame),
  // its boundary vertices included.
  struct Level {
    int span = 0;
    int nu = 0, nv = 0;
    std::vector<double> zmax;
  };

  // Walks the blocks of pyramid level kLevel (-1: the cells) inside block (parent_u,
  // parent_v) of the level above (-1: all of them) along the ray for t in [t0, t1], lowering
  // *x (MuJoCo's nearest hit, -1 = none) and *bound (no hit beyond it matters).
  template <int kLevel>
  void Walk(Ray& ray, double t0, double t1, int parent_u, int parent_v, double* x,
            double* bound) const;
  void WalkFromTop(Ray& ray, double t0, double t1, double* x, double* bound) const;
  static void MakeBasis(Ray& ray);
  // For a ray starting well inside the top box that leaves it through its top or bottom face
  // before it could reach a side face, or the bound: true, and *exit = where it leaves. Then no
  // side wall can be hit and MuJoCo's segment is [0, *exit], so the exact box test is not
  // needed. False otherwise (the caller does the exact test).
  bool ExitsThroughCap(const Ray& ray, double bound, double* exit) const;
  // Cell (r, c)'s two triangles, for a stretch of ray between heights zlo and zhi.
  void TestCell(Ray& ray, int r, int c, double zlo, double zhi, double* x,
                double* bound) const;
  // The nearest side-wall hit among the top box's side-face crossings `all`, or -1.
  double WallHit(const Ray& ray, const double all[6]) const;

  int geom_id_ = -1;
  int nrow_ = 0, ncol_ = 0;
  double size_[4] = {0, 0, 0, 0};
  double dx_ = 0, dy_ = 0;
  double inv_dx_ = 0, inv_dy_ = 0;  // 1 / dx_, 1 / dy_
  double xpos_[3] = {0, 0, 0};
  double xmat_[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double base_pos_[3] = {0, 0, 0}, base_size_[3] = {0, 0, 0};
  double top_pos_[3] = {0, 0, 0}, top_size_[3] = {0, 0, 0};
  std::vector<float> data_;  // MuJoCo's normalised samples, row-major, row 0 at -y
  std::vector<Level> levels_;
};

// CPU seconds the calling thread has used (CLOCK_THREAD_CPUTIME_ID): unlike wall time, it does
// not count the time the thread waited for a core on a busy machine.
double ThreadCpuSeconds();

// Persistent worker threads for SceneCaster::CastBatch: the closed loop casts one physics step's
// firings (about 1,400 rays in 2 ms) at a time, far too few to pay for starting threads on every
// call. The workers sleep on a condition variable between batches and are joined by the
// destructor.
//
// Run splits [0, n) into chunks that the threads (the calling one included) take in turn. Which
// thread takes which chunk varies from run to run, so the task must write each item's result
// from that item alone (as CastBatch does: every ray is cast on its own, with no shared
// scratch); the results are then the same, bit for bit, for any thread count.
class CastPool {
 public:
  // `num_threads` in [1, 256] counts the calling thread: num_threads - 1 workers are started.
  // Throws std::invalid_argument naming the value.
  explicit CastPool(int num_threads);
  ~CastPool();
  CastPool(const CastPool&) = delete;
  CastPool& operator=(const CastPool&) = delete;

  int num_threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Calls task(begin, end) for chunks [begin, end) of at most `chunk` items covering [0, n)
  // once each, on all the threads, and returns when every chunk is done. The first exception a
  // chunk throws is rethrown here once the others have stopped (chunks not started by then are
  // skipped). Calls from different threads take turns; a task must not call Run on its own pool.
  void Run(size_t n, size_t chunk, const std::function<void(size_t, size_t)>& task);

  // CPU seconds all threads (the calling ones included) spent in Run's tasks, summed.
  double cpu_s() const;

 private:
  void WorkerLoop();
  void TakeChunks();  // runs chunks of the current batch until none is left

  std::mutex run_mu_;  // one batch at a time
  mutable std::mutex mu_;  // guards the batch description below and the counters
  std::condition_variable start_cv_, done_cv_;
  uint64_t generation_ = 0;  // bumped for every batch
  bool open_ = false;        // the current batch still takes workers
  size_t active_ = 0;        // workers that joined the current batch and are not done
  bool stop_ = false;
  const std::function<void(size_t, size_t)>* task_ = nullptr;
  size_t n_ = 0, chunk_ = 1;
  std::atomic<size_t> next_{0};  // the first item no thread has taken yet
  std::exception_ptr error_;
  double cpu_s_ = 0;  // guarded by mu_
  std::vector<std::thread> workers_;
};

// Which geoms a ray sees: mj_ray's exclusions, with the same meaning.
struct SceneCasterParams {
  // Geom groups the rays see (mjvOption::geomgroup). As in MuJoCo 2.2.2's mj_ray, planes and
  // heightfields are seen whatever their group. Put the rover's own geoms in a group switched
  // off here so its LiDAR does not see them.
  std::array<mjtByte, mjNGROUP> geomgroup = {1, 1, 1, 1, 1, 1};
  bool see_static = true;  // mj_ray's flg_static: false hides geoms welded to the world
  int body_exclude = -1;   // mj_ray's bodyexclude: this body's geoms are not seen; -1 = none
  double grid_cell_m = 0;  // m, broad-phase cell of the geom grid; 0 = chosen from the geoms
};

// Every geom of a model that mj_ray would see: heightfields through HeightfieldCaster; spheres,
// capsules, ellipsoids, cylinders, boxes and planes through MuJoCo's own mju_rayGeom behind a
// broad phase: a uniform 2-D grid of their bounding boxes (with the z range of each cell and
// of each block of 8 x 8 cells), walked along the ray up to the nearest hit so far. Infinite
// planes are tested by every ray.
class SceneCaster {
 public:
  // Geom poses are taken from `d` (after mj_forward or mj_kinematics), or at qpos0 when `d` is
  // null. Throws std::invalid_argument with the offending value for bad params, or when a geom
  // the rays would see is a mesh (not supported).
  SceneCaster(const mjModel* m, const mjData* d, SceneCasterParams params = {});

  // Distance from `origin` along `unit_dir` (world frame) to the nearest visible geom, or -1
  // when there is none within `max_range_m`; `geom_id` (may be null) gets the geom hit, or -1.
  // Equal distances go to the lower geom id, as in mj_ray. Thread-safe.
  double Cast(const mjtNum origin[3], const mjtNum unit_dir[3], double max_range_m,
              int* geom_id) const;

  // Casts n = unit_dirs.size() / 3 rays over `num_threads` threads (the calling thread is one):
  // origins holds one origin for all rays (3 values) or one per ray (3 n); range_m gets n
  // distances (-1 = miss); geom_id is empty or gets n ids. Threads take chunks of 1024 rays in
  // turn; they are started per call (tens of microseconds): for repeated batches use the
  // overload with a CastPool. Throws std::invalid_argument on mismatched sizes.
  void CastBatch(std::span<const mjtNum> origins, std::span<const mjtNum> unit_dirs,
                 double max_range_m, std::span<double> range_m, std::span<int> geom_id,
                 int num_threads) const;
  // The same on the persistent threads of `pool`, in chunks of kPoolChunk rays (small enough to
  // balance one physics step's 1,400 rays over two threads). Whatever the pool's size, the
  // results are bit-identical to Cast's, ray by ray.
  void CastBatch(std::span<const mjtNum> origins, std::span<const mjtNum> unit_dirs,
                 double max_range_m, std::span<double> range_m, std::span<int> geom_id,
                 CastPool& pool) const;
  static constexpr size_t kPoolChunk = 64;

  // Takes the geoms' poses from `d` again (moving bodies that are not excluded) and rebuilds
  // the grid. Not thread-safe against concurrent Cast calls.
  void UpdatePoses(const mjData* d);

  const SceneCasterParams& params() const { return params_; }
  const std::vector<HeightfieldCaster>& heightfields() const { return heightfields_; }
  int num_primitive_geoms() const { return static_cast<int>(geoms_.size()); }

 private:
  struct Geom {
    int id = -1;
    int type = 0;
    double size[3] = {0, 0, 0};
    double pos[3] = {0, 0, 0};
    double mat[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // world bounding box
  };

  void TakePoses(const mjData* d);
  void BuildGrid();

  SceneCasterParams params_;
  std::vector<int> hfield_geoms_;
  std::vector<HeightfieldCaster> heightfields_;
  std::vector<Geom> geoms_;     // primitive geoms the rays see
  std::vector<int> unbounded_;  // indices into geoms_ of infinite planes: tested by every ray
  std::vector<int> bounded_;    // and of the others: through the grid, or one by one when few
  static constexpr size_t kFewGeoms = 4;
  // The grid: cells of cell_ x cell_ m from (x0_, y0_), nx_ x ny_ of them; cell k's geoms are
  // cell_geoms_[cell_begin_[k] .. cell_begin_[k + 1]), its geoms' z range cell_z_[2k, 2k+1].
  double x0_ = 0, y0_ = 0, cell_ = 1;
  double z_lo_ = 0, z_hi_ = 0;  // the geoms' heights
  int nx_ = 0, ny_ = 0;
  std::vector<int> cell_begin_;
  std::vector<int> cell_geoms_;
  std::vector<double> cell_z_;
  std::vector<double> block_z_;  // the same for blocks of 8 x 8 cells
};

}  // namespace rover::sim

#endif  // ROVER_SIM_RAY_CASTER_H_
