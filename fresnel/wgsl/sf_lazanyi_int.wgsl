// requires: sf_schlick
// Lazanyi with a whole-number alpha in [0, 63] per channel: (1 - c)^alpha by binary
// exponentiation (six squarings), no pow.
fn sf_lazanyi_int(cos_theta: f32, f0: vec3<f32>, a: vec3<f32>, alpha: vec3<i32>) -> vec3<f32> {
    let c = clamp(cos_theta, 0.0, 1.0);
    var base = 1.0 - c;
    var power = vec3<f32>(1.0);
    for (var bit = 0u; bit < 6u; bit++) {
        let on = (alpha & vec3<i32>(1 << bit)) != vec3<i32>(0);
        power = select(power, power * base, on);
        base *= base;
    }
    return sf_schlick(c, f0) - a * (c * power);
}
