// requires: sf_reflect_finite
// Where the exit search of a piece of ray x + t d inside a glass starts (x relative to
// the glass's centre, on or inside its surface; low, high its bounding box): half the
// shorter of the chord of the sphere about the centre through x and the way to the
// box, at least 1e-4 along (the residual is zero at x itself).
fn sf_refract_ahead(x: vec3<f32>, t: vec3<f32>, low: vec3<f32>, high: vec3<f32>) -> f32 {
    let safe = select(t, vec3<f32>(1e-30), abs(t) < vec3<f32>(1e-30));
    let far = max((low - x) / safe, (high - x) / safe);
    var ahead = min(far.x, min(far.y, far.z));
    let chord = -2.0 * dot(x, t);
    if (chord > 0.0) {
        ahead = min(ahead, chord);
    }
    ahead *= 0.5;
    if (!(ahead >= 1e-4) || !sf_reflect_finite(ahead)) {
        ahead = 1e-4;
    }
    return ahead;
}
