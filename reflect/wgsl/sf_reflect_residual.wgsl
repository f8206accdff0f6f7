// requires: sf_reflect_usable
// The residual f(d) = 1 - |p|/|p'| of thesis II at p = x + r d (positions relative to
// the reference point): zero on the stored surface, positive in front of it. `ok` turns
// false where the stored distance is unusable (the residual is then 0).
fn sf_reflect_residual(environment: texture_cube<f32>, environment_sampler: sampler,
                       x: vec3<f32>, r: vec3<f32>, d: f32, ok: ptr<function, bool>) -> f32 {
    var p = x + r * d;
    let len = length(p);
    if (len < 1e-9) {
        p = r;
    }
    let stored = textureSampleLevel(environment, environment_sampler, p, 0.0).a;
    if (!sf_reflect_usable(stored)) {
        *ok = false;
        return 0.0;
    }
    return 1.0 - len / stored;
}
