// requires: sf_reflect_start, sf_reflect_residual, sf_reflect_found
// The safeguarded fixed point (not in the thesis): the fixed point's steps,
// d <- d + |r| (1 - |p|/|p'|), until two iterates' residuals change sign; from then on
// regula falsi steps inside that bracket (the plain iteration jumps back and forth across
// a depth discontinuity, where more steps are not better). `iterations` steps, the same
// reads as the fixed point's. Returns vec4(direction, fallback code).
fn sf_reflect_guarded(environment: texture_cube<f32>, environment_sampler: sampler,
                      x: vec3<f32>, r: vec3<f32>, iterations: i32) -> vec4<f32> {
    var ok = true;
    let start = sf_reflect_start(environment, environment_sampler, x, r, &ok);
    var d = start.y;
    var f = 0.0;
    if (iterations > 0) {  // fixed_point:0 reads no residual
        f = sf_reflect_residual(environment, environment_sampler, x, r, d, &ok);
    }
    var bracketed = false;
    var a = 0.0;
    var f_a = 0.0;
    var b = 0.0;
    var f_b = 0.0;
    for (var i: i32 = 0; i < iterations; i++) {
        var next = max(d + start.x * f, 0.0);
        if (bracketed) {
            let slope = f_a - f_b;
            next = select(a + (b - a) * f_a / slope, b, abs(slope) < 1e-9);
        }
        if (i + 1 < iterations) {
            let f_next = sf_reflect_residual(environment, environment_sampler, x, r, next, &ok);
            if (bracketed) {
                if (f_next > 0.0) {
                    a = next;
                    f_a = f_next;
                } else {
                    b = next;
                    f_b = f_next;
                }
            } else if ((f > 0.0) != (f_next > 0.0)) {
                bracketed = true;
                if (f > 0.0) {
                    a = d;
                    f_a = f;
                    b = next;
                    f_b = f_next;
                } else {
                    a = next;
                    f_a = f_next;
                    b = d;
                    f_b = f;
                }
            }
            f = f_next;
        }
        d = next;
    }
    return sf_reflect_found(x, r, d, ok);
}
