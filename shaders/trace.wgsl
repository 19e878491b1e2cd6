// The traversal: a stack walk over the word buffer, front to back, in mirrored space (every axis
// along which the ray direction is negative is flipped, x -> 2^D - x, so the ray only ever moves
// towards +x, +y, +z; a mirrored child slot s is the stored slot s ^ mirror). Bricks (level D-2)
// are descended into: their level D-1 children are 8-bit masks, their voxels bits.
// Mirrored function by function by svdag_core::trace (same names, same f32 steps).

const MISS: u32 = 0xffffffffu;
const INSIDE: u32 = 3u;
const MAX_STEPS: u32 = 65536u;
const MIN_DIR: f32 = 1e-20;
const STACK_DEPTH: u32 = 22u;

struct Ray {
    o: vec3<f32>,
    inv_d: vec3<f32>,
    mirror: u32,
}

struct Hit {
    // Corner of the hit node in voxels (unmirrored).
    cell: vec3<u32>,
    // Its level, or MISS.
    level: u32,
    // Ray parameter at which the ray enters it.
    t: f32,
    // Axis of the entered face, or INSIDE.
    axis: u32,
    steps: u32,
}

fn make_ray(o: vec3<f32>, d: vec3<f32>, grid: f32) -> Ray {
    var r: Ray;
    var oo = o;
    var m = 0u;
    if (d.x < 0.0) { oo.x = grid - o.x; m = m | 1u; }
    if (d.y < 0.0) { oo.y = grid - o.y; m = m | 2u; }
    if (d.z < 0.0) { oo.z = grid - o.z; m = m | 4u; }
    r.o = oo;
    r.inv_d = vec3<f32>(1.0 / max(abs(d.x), MIN_DIR), 1.0 / max(abs(d.y), MIN_DIR), 1.0 / max(abs(d.z), MIN_DIR));
    r.mirror = m;
    return r;
}

// Ray parameters at the planes x = c.x, y = c.y, z = c.z (mirrored space).
fn plane_t(r: Ray, c: vec3<u32>) -> vec3<f32> {
    return (vec3<f32>(c) - r.o) * r.inv_d;
}

fn slot_offset(slot: u32) -> vec3<u32> {
    return vec3<u32>(slot & 1u, (slot >> 1u) & 1u, (slot >> 2u) & 1u);
}

// The mirrored slot of the child the ray is in at t_in: above each mid-plane it has crossed.
fn first_child(r: Ray, p: vec3<u32>, half: u32, t_in: f32) -> u32 {
    let tm = plane_t(r, p + vec3<u32>(half));
    return select(0u, 1u, tm.x <= t_in) | select(0u, 2u, tm.y <= t_in) | select(0u, 4u, tm.z <= t_in);
}

fn first_axis(step: u32) -> u32 {
    if ((step & 1u) != 0u) { return 0u; }
    if ((step & 2u) != 0u) { return 1u; }
    return 2u;
}

// Whether stored slot `slot` of node `node` at `level` is present (x) and the child's value (y):
// its word index above the bricks, its 8-bit voxel mask inside a brick.
fn child_of(level: u32, node: u32, slot: u32, brick_level: u32) -> vec2<u32> {
    if (level < brick_level) {
        let mask = child_mask(word(node));
        if (!has_child(mask, slot)) { return vec2<u32>(0u, 0u); }
        return vec2<u32>(1u, word(node + 1u + child_rank(mask, slot)));
    }
    if (level == brick_level) {
        let m = brick_octant_mask(word(node), word(node + 1u), slot);
        return vec2<u32>(select(0u, 1u, m != 0u), m);
    }
    return vec2<u32>(select(0u, 1u, has_child(node, slot)), 0u);
}

// child_of in a TDAG: above the bricks `node` is the bit position of the node's references,
// `mask` its stored child mask and `w` its level's reference width; the child's value is its
// reference (code and symmetry).
fn tdag_child_of(level: u32, node: u32, mask: u32, w: u32, slot: u32, brick_level: u32) -> vec2<u32> {
    if (level < brick_level) {
        if (!has_child(mask, slot)) { return vec2<u32>(0u, 0u); }
        return vec2<u32>(1u, tdag_child(w, node, child_rank(mask, slot)));
    }
    return child_of(level, node, slot, brick_level);
}

// The first node at level max_level (clamped to 1..=depth) that the ray o + t d, 0 <= t <= t_max,
// enters.
// With `symmetric` (a TDAG, compact layout) every child reference carries its child's symmetry,
// and the walk keeps, per level, the slot map `imap` from real (mirrored) slots to the stored
// node's: the ray's mirror at the root, composed with the inverse of each symmetry on the way
// down (symmetry.wgsl). Above the bricks a TDAG's stack entry packs the slot, the node's mask
// (bits 3-10), its level's reference width (bits 11-16) and the map's 9 bits (bits 17-25).
fn trace(o: vec3<f32>, d: vec3<f32>, t_max: f32, depth: u32, max_level: u32, symmetric: u32) -> Hit {
    let grid_u = 1u << depth;
    let grid = f32(grid_u);
    let r = make_ray(o, d, grid);
    var hit: Hit;
    hit.cell = vec3<u32>(0u);
    hit.level = MISS;
    hit.t = 0.0;
    hit.axis = INSIDE;
    hit.steps = 0u;
    let t0 = plane_t(r, vec3<u32>(0u));
    let t1 = plane_t(r, vec3<u32>(grid_u));
    var t_in = max(max(t0.x, t0.y), t0.z);
    let t_out = min(min(t1.x, t1.y), t1.z);
    var axis = first_axis(select(0u, 1u, t0.x == t_in) | select(0u, 2u, t0.y == t_in) | select(0u, 4u, t0.z == t_in));
    if (t_in < 0.0) {
        t_in = 0.0;
        axis = INSIDE;
    }
    if (t_in > t_out || t_in > t_max) {
        return hit;
    }
    let target_level = clamp(max_level, 1u, depth);
    let brick_level = depth - 2u;
    var stack_node: array<u32, STACK_DEPTH>;
    var stack_slot: array<u32, STACK_DEPTH>;
    var imap = IDENTITY_MAP ^ (r.mirror * SLOT_BIT0);
    var level = 0u;
    var node = 0u;
    var mask = 0u;
    var w = 0u;
    if (symmetric != 0u) {
        if (brick_level > 0u) {
            let n = tdag_root();
            node = n.x;
            mask = n.y;
            w = n.z;
        } else {
            node = tdag_brick(0u, 0u);
        }
    }
    var p = vec3<u32>(0u);
    var size = grid_u;
    var slot = first_child(r, p, size >> 1u, t_in);
    var steps = 0u;
    loop {
        steps = steps + 1u;
        if (steps > MAX_STEPS || t_in > t_max) { break; }
        let half = size >> 1u;
        let c = p + slot_offset(slot) * half;
        // A TDAG's map holds the mirror too.
        var stored = slot ^ r.mirror;
        if (symmetric != 0u) { stored = map_slot(imap, slot); }
        var child: vec2<u32>;
        if (symmetric != 0u) {
            child = tdag_child_of(level, node, mask, w, stored, brick_level);
        } else {
            child = child_of(level, node, stored, brick_level);
        }
        if (child.x == 1u) {
            if (level + 1u == target_level) {
                hit.level = target_level;
                hit.t = t_in;
                hit.axis = axis;
                let mirrored = vec3<bool>((r.mirror & 1u) != 0u, (r.mirror & 2u) != 0u, (r.mirror & 4u) != 0u);
                hit.cell = select(c, vec3<u32>(grid_u) - c - vec3<u32>(half), mirrored);
                break;
            }
            stack_node[level] = node;
            stack_slot[level] = slot;
            node = child.y;
            if (symmetric != 0u && level < brick_level) {
                stack_slot[level] = slot | (mask << 3u) | (w << 11u) | (pack_map(imap) << 17u);
                if (level + 1u < brick_level) {
                    imap = child_map(imap, child.y & 63u);
                    let n = tdag_node(level + 1u, child.y >> TDAG_SYMMETRY_BITS);
                    node = n.x;
                    mask = n.y;
                    w = n.z;
                } else {
                    // An oriented brick: stored as its parent sees it, no symmetry to compose.
                    node = tdag_brick(brick_level, child.y);
                }
            }
            p = c;
            size = half;
            level = level + 1u;
            slot = first_child(r, p, size >> 1u, t_in);
            continue;
        }
        // Advance to the next child along the ray, leaving finished nodes.
        var done = false;
        loop {
            let h = size >> 1u;
            let cc = p + slot_offset(slot) * h;
            let t1c = plane_t(r, cc + vec3<u32>(h));
            let t_exit = min(min(t1c.x, t1c.y), t1c.z);
            let step = select(0u, 1u, t1c.x == t_exit) | select(0u, 2u, t1c.y == t_exit) | select(0u, 4u, t1c.z == t_exit);
            if ((slot & step) == 0u) {
                slot = slot | step;
                t_in = t_exit;
                axis = first_axis(step);
                break;
            }
            if (level == 0u) {
                done = true;
                break;
            }
            level = level - 1u;
            size = size << 1u;
            p = p & vec3<u32>(~(size - 1u));
            node = stack_node[level];
            slot = stack_slot[level];
            // Leaving a brick's octant keeps the brick's symmetry; above the bricks it was pushed.
            if (symmetric != 0u && level < brick_level) {
                mask = (slot >> 3u) & 0xffu;
                w = (slot >> 11u) & 63u;
                imap = unpack_map(slot >> 17u);
                slot = slot & 7u;
            }
        }
        if (done) { break; }
    }
    hit.steps = steps;
    return hit;
}
