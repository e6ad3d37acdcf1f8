// The MuJoCo world of a terrain: MJCF text (a heightfield of the ground without rocks, rocks as
// box / ellipsoid geoms, the rover of models/rover.xml at its start pose) and the heightfield
// data file it refers to.
//
// Heightfield conventions of MuJoCo 2.2.2 that this relies on (tests/sim/scene_test.cc checks
// each on the compiled model):
// - the custom binary format is int32 nrow, int32 ncol, then nrow * ncol float32, row-major;
//   row 0 is the field's -y edge (unlike a PNG, whose first image row is +y), column 0 its -x
//   edge; vertex (r, c) is at x = -size[0] + 2 size[0] c / (ncol - 1), likewise y;
// - on load the data are rescaled to [0, 1] ((v - min) / (max - min)); the surface is then
//   geom z + size[2] * data, and the solid reaches size[3] below the geom z.
// So the file holds GroundHeight - z_min (its minimum is exactly 0), size[2] = its maximum and
// the geom stands at z = z_min: the compiled surface equals Terrain::GroundHeight at every
// vertex (to float precision) and is MuJoCo's two triangles per cell in between.
//
// World geoms: the ground `ground` in group 0, rocks `rock:<name>` in group 1 (the rover uses
// groups 2 and 3 only). Angles inside: radians (rover.xml sets <compiler angle="radian">).
//
// Two heightfields when SceneParams::physics_resolution asks for a coarser contact field: the
// contact search of a wheel against a heightfield costs with the cells under it (on an 80 m
// field at 0.05 m the rover steps about 4,000 times a second, at 0.2 m about 19,000), while the
// LiDAR needs the exact surface. Then `ground` (asset `terrain`) is the exact field, seen by rays
// but without contacts (contype = conaffinity = 0), and `ground_physics` (asset
// `terrain_physics`, group 4) is the same sim::Terrain sampled coarser, which the rover touches.
// The physics field is fully transparent (rgba alpha 0): MuJoCo 2.2.2's mj_ray, and so
// SceneCaster, see heightfields whatever their group, but skip invisible geoms, so the rays (and
// mj_ray, the oracle of the caster's tests) see the exact field only; the viewer shows it too.
#ifndef ROVER_SIM_SCENE_H_
#define ROVER_SIM_SCENE_H_

#include <mujoco/mujoco.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "rover/sim/mujoco_model.h"
#include "rover/sim/rover.h"
#include "rover/sim/terrain.h"

namespace rover::sim {

// The text of models/rover.xml as it was when this library was built.
const std::string& BuiltInRoverModel();

struct SceneParams {
  std::string name = "scene";  // the MJCF model name
  // The rover's start pose: chassis origin above (x, y), heading yaw (rad, from +x towards +y).
  double start_x = 0, start_y = 0, start_yaw = 0;
  // The wheel bottoms start this far above the highest ground under any wheel (m), so that the
  // rover drops a little and settles instead of starting in penetration.
  double drop_m = 0.01;
  // Spacing of the `ground` heightfield's vertices (m), the one the LiDAR sees; 0 = the
  // terrain's resolution. Must divide the terrain size into a whole number of cells (to 1e-6
  // relative).
  double hfield_resolution = 0;
  // Spacing of a separate contact heightfield (m), about: the terrain size is split into the
  // nearest whole number of cells on each axis. 0, or anything not coarser than the ground
  // field, = one heightfield for rays and contacts.
  double physics_resolution = 0;
  // The wheels' contacts with the heightfield: rover/sim/wheel_contact.h's collider (true, the
  // default) or MuJoCo's (false), always written into the MJCF as the custom numeric field
  // kWheelContactField, so a scene says which it was made with whatever the build.
  bool wheel_contact = true;
  double base_m = 1.0;                      // depth of the heightfield solid below its lowest point
  std::string hfield_file = "terrain.bin";  // the file name the MJCF refers to
  std::string physics_hfield_file = "terrain_physics.bin";  // the contact field's, if any
  // The rover's MJCF file, inlined into the scene (so scene.xml needs no other model file);
  // empty = BuiltInRoverModel().
  std::filesystem::path rover_model;
};

// What BuildScene makes: the MJCF and the heightfield file it names (relative), byte for byte
// deterministic in (terrain, params).
struct SceneFiles {
  std::string xml;
  std::string hfield_name;   // = params.hfield_file
  std::string hfield_bytes;  // MuJoCo's custom binary heightfield format
  int nrow = 0, ncol = 0;    // heightfield vertices along y and x
  double hfield_resolution = 0;  // m, the vertex spacing actually used (x; y is the same)
  double z_min = 0, z_max = 0;   // m, the ground's lowest and highest vertex
  // The contact heightfield, when there is a separate one (physics_nrow > 0), in the same
  // format; otherwise physics_nrow = physics_ncol = 0 and `ground` takes the contacts.
  std::string physics_hfield_name;
  std::string physics_hfield_bytes;
  int physics_nrow = 0, physics_ncol = 0;
  double physics_resolution_x = 0, physics_resolution_y = 0;  // m, its vertex spacing
  double physics_z_min = 0, physics_z_max = 0;                // m, its lowest and highest vertex
  double start_z = 0;            // m, the chassis origin's height in the MJCF
  int num_rocks = 0;
};

// Throws std::invalid_argument on bad params (naming the value), std::runtime_error when the
// rover model cannot be read.
SceneFiles BuildScene(const Terrain& terrain, const SceneParams& params);

// The compiled world and the rover bound to it. The rover refers to model, so they live and
// move together.
struct Scene {
  ModelPtr model;
  std::unique_ptr<Rover> rover;
  SceneFiles files;  // BuildScene's, without the heightfields' bytes (the model holds them)
};

// The files BuildScene made, as MuJoCo's virtual files (one or two heightfields).
std::vector<VirtualFile> HeightfieldFiles(const SceneFiles& files);

// BuildScene, compiled from memory (the heightfields as VirtualFiles). Throws like BuildScene,
// and std::runtime_error with MuJoCo's message if it does not compile.
Scene LoadScene(const Terrain& terrain, const SceneParams& params = {},
                RoverParams rover_params = {});

}  // namespace rover::sim

#endif  // ROVER_SIM_SCENE_H_
