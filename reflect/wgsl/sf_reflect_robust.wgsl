// requires: sf_reflect_box_exit, sf_reflect_finite, sf_reflect_residual, sf_reflect_found
// The robust variant (GPU Gems 3, ch. 17): a linear search at `steps` equal intervals
// of the ray to 1.05 times its exit from the room's box finds the first sign change of the residual, then
// `iterations` regula falsi steps keep the bracket. Where nothing is bracketed it
// answers the box proxy (code 2), and r where x is outside the box (code 3).
fn sf_reflect_robust(environment: texture_cube<f32>, environment_sampler: sampler,
                     x: vec3<f32>, r: vec3<f32>, low: vec3<f32>, high: vec3<f32>, steps: i32,
                     iterations: i32) -> vec4<f32> {
    let far = sf_reflect_box_exit(x, r, low, high);
    if (far < 0.0 || !sf_reflect_finite(far)) {
        return vec4<f32>(r, 3.0);
    }
    var ok_a = true;
    var a = 0.0;
    var f_a = sf_reflect_residual(environment, environment_sampler, x, r, 0.0, &ok_a);
    var b = 0.0;
    var f_b = 0.0;
    var bracketed = false;
    for (var i: i32 = 1; i <= steps; i++) {
        var ok_b = true;
        b = (far * 1.05) * (f32(i) / f32(steps));
        f_b = sf_reflect_residual(environment, environment_sampler, x, r, b, &ok_b);
        if (ok_a && ok_b && f_a > 0.0 && f_b <= 0.0) {
            bracketed = true;
            break;
        }
        a = b;
        f_a = f_b;
        ok_a = ok_b;
    }
    if (!bracketed) {
        let p = x + r * far;
        return vec4<f32>(p, 2.0);
    }
    var ok = true;
    var d = b;
    for (var j: i32 = 0; j < iterations; j++) {
        let slope = f_a - f_b;
        d = select(a + (b - a) * f_a / slope, b, abs(slope) < 1e-9);
        if (j + 1 < iterations) {
            let f_d = sf_reflect_residual(environment, environment_sampler, x, r, d, &ok);
            if (f_d > 0.0) {
                a = d;
                f_a = f_d;
            } else {
                b = d;
                f_b = f_d;
            }
        }
    }
    return sf_reflect_found(x, r, d, ok);
}
