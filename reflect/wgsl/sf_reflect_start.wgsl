// requires: sf_reflect_usable
// |r| (the distance classical environment mapping reads in direction r) and the start
// d0 with |x + r d0| = |r|: exact where the environment is a sphere around the
// reference point. Returns vec2(|r|, d0); `ok` turns false where |r| is unusable.
fn sf_reflect_start(environment: texture_cube<f32>, environment_sampler: sampler, x: vec3<f32>,
                    r: vec3<f32>, ok: ptr<function, bool>) -> vec2<f32> {
    let stored = textureSampleLevel(environment, environment_sampler, r, 0.0).a;
    var radius = 1.0;
    if (sf_reflect_usable(stored)) {
        radius = stored;
    } else {
        *ok = false;
    }
    let b = dot(x, r);
    let disc = b * b - dot(x, x) + radius * radius;
    return vec2<f32>(radius, max(-b + sqrt(max(disc, 0.0)), 0.0));
}
