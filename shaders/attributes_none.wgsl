// The kernel variant without an attribute buffer (every structure without colours or normals):
// hits are grey and lit along the entered face. It stands in for attributes.wgsl, whose binding
// this variant does not have, so that such a structure runs exactly the kernel it ran before
// attributes existed.

// What a hit is shaded with: the grey ALBEDO and the entered face's normal.
fn surface(hit: Hit, face: vec3<f32>) -> Surface {
    return Surface(vec3<f32>(ALBEDO), face);
}
