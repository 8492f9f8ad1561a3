#pragma once
// Closed, outward-oriented procedural meshes (metres, y-up axes), for tests and synthetic objects.
//
// merge_meshes concatenates parts. A union of DISJOINT closed parts is still closed (check_mesh
// counts no boundary edge) and ray parity is right for it; overlapping or touching parts are not a
// manifold union: points inside two parts cross an even number of faces and read as outside. Build
// furniture from parts that neither overlap nor touch.
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "metrics/mesh.hpp"

namespace unihm {

// Axis-aligned box of full size (sx, sy, sz) around centre: 8 vertices, 12 faces.
TriangleMesh box_mesh(const Eigen::Vector3f& size, const Eigen::Vector3f& centre = Eigen::Vector3f::Zero());

// Icosahedron subdivided `subdivisions` times, vertices on the sphere: 20 * 4^s faces (s = 5: 20,480).
TriangleMesh icosphere_mesh(float radius, int subdivisions, const Eigen::Vector3f& centre = Eigen::Vector3f::Zero());

// Torus around the y axis: ring radius R (centre to tube centre), tube radius r < R,
// major x minor segments quads (2 M m faces).
TriangleMesh torus_mesh(float major_radius, float minor_radius, int major_segments, int minor_segments,
                        const Eigen::Vector3f& centre = Eigen::Vector3f::Zero());

// Cylinder along y from -half_height to +half_height, closed by fan caps.
TriangleMesh cylinder_mesh(float radius, float half_height, int segments,
                           const Eigen::Vector3f& centre = Eigen::Vector3f::Zero());

// Capsule along y: a cylinder of the given half height capped by hemispheres of `radius`
// (rings = latitude bands per hemisphere).
TriangleMesh capsule_mesh(float radius, float half_height, int segments, int rings = 8,
                          const Eigen::Vector3f& centre = Eigen::Vector3f::Zero());

// Concatenation of the parts' vertices and faces (indices shifted); see the note above on closedness.
TriangleMesh merge_meshes(const std::vector<TriangleMesh>& parts);

}  // namespace unihm
