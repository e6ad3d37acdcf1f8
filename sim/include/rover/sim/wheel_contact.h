// An analytic cylinder-heightfield collider for the rover's wheels, installed into MuJoCo
// 2.2.2's collision table (mjCOLLISIONFUNC[mjGEOM_HFIELD][mjGEOM_CYLINDER]) in place of
// mjc_ConvexHField, which runs libccd's MPR on every triangle prism under a wheel and makes one
// contact per penetrated prism (issue 9: collision is ~60 % of a physics step).
//
// The wheel is taken as three discs of its radius across its width, at the two rims (+-half
// length along the axis, where a cylinder's deepest point against any plane lies unless the
// axis is vertical) and in the middle. Each disc's plane cuts the heightfield's triangles
// (MuJoCo's two per cell, diagonal from vertex (r, c) to (r + 1, c + 1)) into a polyline, and
// the disc touches the polyline where the distance from its centre has a local minimum:
// - inside a segment (a face contact): the triangle's plane against the disc, exactly: normal
//   the triangle's upward normal n, dist = (centre - vertex).n - R |n - (n.a) a| (a the axis),
//   the wheel point the disc's lowest point along -n;
// - at a segment end (an edge contact, the disc on a ridge or a step edge), which is a local
//   minimum only when both segments meeting there have their closest point there: normal from
//   the edge point to the disc centre (as MuJoCo's mjc_fixNormal sets a cylinder's round wall),
//   dist = |centre - edge point| - R.
// Contacts within 0.1 rad of a deeper one on the same disc are dropped (near-duplicates); at
// most 4 per disc, 12 per wheel. On flat or planar ground that is one contact per disc with the
// plane's exact depth and normal.
//
// mjContact as MuJoCo's heightfield collider fills it: geom1 the heightfield, geom2 the
// cylinder (the table's order), frame[0..2] the normal from the heightfield to the cylinder,
// frame[3..8] zero (MuJoCo completes the frame), dist < 0 in penetration, pos midway between
// the wheel's point and the ground's. Contacts are made for dist < margin; unlike MuJoCo 2.2.2's
// mjc_ConvexHField (which raises the prisms by the margin and reports dist shifted by it), dist
// is the true signed distance whatever the margin. Deterministic: plain arithmetic in a fixed
// order.
//
// Switch, per model: a custom numeric field kWheelContactField (MJCF
// <custom><numeric name="rover_wheel_contact" data="1"/></custom>), 1 = this collider, 0 =
// MuJoCo's; a model without it uses the build's default (CMake option
// ROVER_WHEEL_CONTACT_DEFAULT, OFF). Scenes written by rover/sim/scene.h always carry the field
// (SceneParams::wheel_contact, this collider by default). The table entry is set once, before main, to a dispatcher
// that hands every other model, and any cylinder this collider does not take (half length
// above its radius, such as the mast, or an axis within 45 degrees of vertical: a wheel lying
// on its side), to MuJoCo's own function with the same arguments, so those results are MuJoCo's
// bit for bit.
//
// Measured (issue 9, rover_ray_bench BM_Physics: the rover 12 s at 2 m/s on marscape over the
// bumps; CPU per step, 3 interleaved repetitions, this 2-core machine; contacts per step mean /
// max): contact field 0.1 m: MuJoCo's 157-160 us, 22.8 / 56 contacts, 2.76 Newton iterations;
// this collider 35-45 us, 9.2 / 14, 1.52. 0.05 m: 324-353 us against 48-68 us; 0.2 m: 83-98 us
// against 35 us. Instructions per mj_step (callgrind): 1.16 M -> 0.36 M, of which this collider
// 57 k (libccd's MPR was 474 k). In the marscape roughness run the physics stage takes 0.92-0.95 s
// instead of 4.1-4.3 s.
#ifndef ROVER_SIM_WHEEL_CONTACT_H_
#define ROVER_SIM_WHEEL_CONTACT_H_

#include <mujoco/mujoco.h>

namespace rover::sim {

inline constexpr const char* kWheelContactField = "rover_wheel_contact";

// ROVER_WHEEL_CONTACT_DEFAULT of this build.
bool WheelContactBuildDefault();

// Whether `m`'s cylinder-heightfield pairs use this collider (its numeric field, else the
// build's default).
bool UsesWheelContact(const mjModel* m);

// Sets the numeric field of a model that has one (e.g. a copy, for a benchmark). Throws
// std::invalid_argument when `m` has no such field.
void SetWheelContact(mjModel* m, bool on);

// Whether the dispatcher is in MuJoCo's table (it is, from before main, in any program that
// links this file; sim::Rover refers to it so that every simulator program does).
bool WheelContactInstalled();

// The collider itself: contacts of heightfield geom `hfield` and cylinder geom `cylinder` into
// con (room for mjMAXCONPAIR), from d's geom_xpos / geom_xmat. Returns their number, or -1 when
// it does not take the pair (not a heightfield and a cylinder, or a cylinder as above).
int WheelHeightfieldContacts(const mjModel* m, const mjData* d, mjContact* con, int hfield,
                             int cylinder, mjtNum margin);

// MuJoCo's own function for the pair, as the table held it before the dispatcher.
mjfCollision MujocoHeightfieldCylinder();

}  // namespace rover::sim

#endif  // ROVER_SIM_WHEEL_CONTACT_H_
