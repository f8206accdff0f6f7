// The solid angle of the face rectangle from the face centre to (x, y), the face at
// distance 1 (thesis III; the texel solid angle is four of these).
fn sf_cluster_corner(x: f32, y: f32) -> f32 {
    return atan2(x * y, sqrt(x * x + y * y + 1.0));
}
