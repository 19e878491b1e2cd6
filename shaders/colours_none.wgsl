// The kernel variant without a colour buffer (every structure without colours): hits are grey.
// It stands in for colours.wgsl, whose binding this variant does not have, so that a structure
// without colours runs exactly the kernel it ran before colours existed.

// The albedo a hit is shaded with: the grey ALBEDO.
fn surface_albedo(hit: Hit) -> vec3<f32> {
    return vec3<f32>(ALBEDO);
}
