#pragma once

// Part regions at runtime (spec 2.8, 3.9): keyview-transform interpolation by the view angle and
// the geometry that lets a layer ride on the deformed mesh. Pure functions, no allocation.
//
// Transforms are 3x3 affine matrices (glm, column-major, acting on column vectors) in character
// coordinates C (px, y up). A keyview transform T = [[A, t], [0, 0, 1]] is anchor-relative: it
// maps x to a + t + A (x - a) for the layer's anchor a.

#include <glm/mat2x2.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/base/Joints.hpp>

namespace puppet::scene {

// w(theta) = (1 - sin theta) / 2: 0 at the left keyview pi/2, 1 at the right keyview 3 pi/2.
double keyviewWeight(double theta);

// TRS interpolation of spec 2.8: A = R(phi) [[sx, k], [0, sy]]; lerp t, phi on the shortest arc,
// log sx, k and log |sy|. w = 0 and w = 1 return `left` and `right` exactly.
glm::dmat3 interpolateKeyviews(const glm::dmat3& left, const glm::dmat3& right, double w);

// The anchor-relative transform of a layer for this frame: Smooth interpolates by theta,
// Discrete takes the current view's key (left key in the Left view), None is the identity.
glm::dmat3 keyviewTransform(annotation::Translate translate, const glm::dmat3& left,
                            const glm::dmat3& right, double theta, Dir view);

// The rest-space map x -> a + t + A (x - a) of an anchor-relative transform.
glm::dmat3 anchoredMap(const glm::dmat3& t, const glm::dvec2& anchor);

glm::dvec2 apply(const glm::dmat3& m, const glm::dvec2& p);

// Barycentric coordinates (b0, b1, b2) of p in triangle (p0, p1, p2); false for a degenerate
// triangle.
bool barycentric(const glm::dvec2& p, const glm::dvec2& p0, const glm::dvec2& p1,
                 const glm::dvec2& p2, double b[3]);

// The point of triangle (p0, p1, p2) nearest p, as barycentric coordinates (all >= 0).
void closestBarycentric(const glm::dvec2& p, const glm::dvec2& p0, const glm::dvec2& p1,
                        const glm::dvec2& p2, double b[3]);

// Rotation angle of the polar decomposition of a 2x2 matrix (the nearest rotation), rad.
double polarAngle(const glm::dmat2& j);

}  // namespace puppet::scene
