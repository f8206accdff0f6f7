// Schlick's reflectance of a dielectric of relative index eta (> 1) at the cosine c of
// the angle outside it: F0 = ((eta - 1)/(eta + 1))^2, F0 + (1 - F0)(1 - c)^5.
fn sf_refract_schlick(eta: f32, c: f32) -> f32 {
    var f0 = (eta - 1.0) / (eta + 1.0);
    f0 *= f0;
    let m = 1.0 - c;
    let m2 = m * m;
    return f0 + (1.0 - f0) * (m2 * m2 * m);
}
