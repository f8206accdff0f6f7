// requires: sf_reflect_start, sf_reflect_residual, sf_reflect_found
// Distance impostors, the fixed-point step of thesis II: d <- d + |r| (1 - |p|/|p'|),
// `iterations` times from the start d0. Returns vec4(direction, fallback code).
fn sf_reflect_fixed_point(environment: texture_cube<f32>, environment_sampler: sampler,
                          x: vec3<f32>, r: vec3<f32>, iterations: i32) -> vec4<f32> {
    var ok = true;
    let start = sf_reflect_start(environment, environment_sampler, x, r, &ok);
    var d = start.y;
    for (var i: i32 = 0; i < iterations; i++) {
        let f = sf_reflect_residual(environment, environment_sampler, x, r, d, &ok);
        d = max(d + start.x * f, 0.0);
    }
    return sf_reflect_found(x, r, d, ok);
}
