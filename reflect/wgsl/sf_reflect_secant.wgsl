// requires: sf_reflect_start, sf_reflect_residual, sf_reflect_found
// Distance impostors, the secant step of thesis II between guesses l and p:
// d_new = d_p + (d_l - d_p) f_p / (f_p - f_l), from l = d0 and p = one fixed-point
// step, `iterations` times. Returns vec4(direction, fallback code).
fn sf_reflect_secant(environment: texture_cube<f32>, environment_sampler: sampler,
                     x: vec3<f32>, r: vec3<f32>, iterations: i32) -> vec4<f32> {
    var ok = true;
    let start = sf_reflect_start(environment, environment_sampler, x, r, &ok);
    var d_l = start.y;
    var f_l = sf_reflect_residual(environment, environment_sampler, x, r, d_l, &ok);
    var d_p = max(d_l + start.x * f_l, 0.0);
    var f_p = sf_reflect_residual(environment, environment_sampler, x, r, d_p, &ok);
    for (var i: i32 = 0; i < iterations; i++) {
        let slope = f_p - f_l;
        let d_new = select(d_p + (d_l - d_p) * f_p / slope, d_p, abs(slope) < 1e-9);
        d_l = d_p;
        f_l = f_p;
        d_p = max(d_new, 0.0);
        if (i + 1 < iterations) {
            f_p = sf_reflect_residual(environment, environment_sampler, x, r, d_p, &ok);
        }
    }
    return sf_reflect_found(x, r, d_p, ok);
}
