//! Twin of `shaders/trace.wgsl`: the traversal, a stack walk over the word buffer, front to back,
//! in mirrored space.

use super::encoding::{brick_octant_mask, child_mask, child_rank, has_child};
use super::symmetry::{IDENTITY_MAP, SLOT_BIT0, child_map, map_slot, pack_map, unpack_map};
use super::tdag::{TDAG_SYMMETRY_BITS, tdag_brick, tdag_child, tdag_node, tdag_root};
use super::words::word;
use super::{Hit, INSIDE, MAX_STEPS, MIN_DIR, MISS, STACK_DEPTH, mul, sub};

/// A ray in mirrored space.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    /// Origin, mirrored.
    pub o: [f32; 3],
    /// `1 / max(|d|, MIN_DIR)` per axis.
    pub inv_d: [f32; 3],
    /// Bit `a` set when axis `a` is mirrored.
    pub mirror: u32,
}

/// Mirrors a grid-space ray so that it travels towards +x, +y, +z.
pub fn make_ray(o: [f32; 3], d: [f32; 3], grid: f32) -> Ray {
    let mut oo = o;
    let mut m = 0;
    for a in 0..3 {
        if d[a] < 0.0 {
            oo[a] = grid - o[a];
            m |= 1 << a;
        }
    }
    let inv_d = [0, 1, 2].map(|a| 1.0 / d[a].abs().max(MIN_DIR));
    Ray { o: oo, inv_d, mirror: m }
}

/// Ray parameters at the planes `x = c.x`, `y = c.y`, `z = c.z` (mirrored space).
pub fn plane_t(r: &Ray, c: [u32; 3]) -> [f32; 3] {
    mul(sub(c.map(|x| x as f32), r.o), r.inv_d)
}

/// The offset of mirrored child slot `slot` in units of the child size.
pub fn slot_offset(slot: u32) -> [u32; 3] {
    [slot & 1, (slot >> 1) & 1, (slot >> 2) & 1]
}

/// The mirrored slot of the child of the node at corner `p` (children of size `half`) that the
/// ray is in at parameter `t_in`: above the mid-plane of each axis it has crossed.
pub fn first_child(r: &Ray, p: [u32; 3], half: u32, t_in: f32) -> u32 {
    let tm = plane_t(r, p.map(|x| x + half));
    u32::from(tm[0] <= t_in) | u32::from(tm[1] <= t_in) << 1 | u32::from(tm[2] <= t_in) << 2
}

/// The lowest axis whose bit is set in `step` (a non-empty 3-bit set).
pub fn first_axis(step: u32) -> u32 {
    if step & 1 != 0 {
        0
    } else if step & 2 != 0 {
        1
    } else {
        2
    }
}

/// Whether stored slot `slot` of the node `node` at `level` of an SVO or DAG is present, and the
/// child's value: the child's pointer word above the bricks, the child's 8-bit voxel mask inside a
/// brick (a TDAG's bricks too, through [`tdag_child_of`]).
pub fn child_of(words: &[u32], level: u32, node: u32, slot: u32, brick_level: u32) -> (bool, u32) {
    if level < brick_level {
        let mask = child_mask(word(words, node));
        if !has_child(mask, slot) {
            return (false, 0);
        }
        return (true, word(words, node + 1 + child_rank(mask, slot)));
    }
    if level == brick_level {
        let m = brick_octant_mask(word(words, node), word(words, node + 1), slot);
        return (m != 0, m);
    }
    (has_child(node, slot), 0)
}

/// [`child_of`] in a TDAG: above the bricks `node` is the bit position of the node's references,
/// `mask` its stored child mask and `w` its level's reference width; the child's value is its
/// reference (code and symmetry).
#[allow(clippy::too_many_arguments)] // the WGSL function's parameters, one for one
pub fn tdag_child_of(
    words: &[u32],
    level: u32,
    node: u32,
    mask: u32,
    w: u32,
    slot: u32,
    brick_level: u32,
) -> (bool, u32) {
    if level < brick_level {
        if !has_child(mask, slot) {
            return (false, 0);
        }
        return (true, tdag_child(words, w, node, child_rank(mask, slot)));
    }
    child_of(words, level, node, slot, brick_level)
}

/// The first node at level `max_level` (clamped to `1..=depth`) that the ray `o + t d`,
/// `0 <= t <= t_max`, enters: a stack walk over the word buffer, front to back. With `symmetric`
/// (a TDAG, compact layout) every child reference carries its child's symmetry, and the walk keeps,
/// per level, the slot map `imap` from real (mirrored) slots to the stored node's: the ray's
/// mirror at the root, composed with the inverse of each symmetry on the way down. Above the
/// bricks a TDAG's stack entry packs the slot, the node's mask (bits 3–10), its level's reference
/// width (bits 11–16) and the map's 9 bits (bits 17–25).
#[allow(clippy::too_many_arguments)] // the WGSL function's parameters, one for one
pub fn trace(words: &[u32], o: [f32; 3], d: [f32; 3], t_max: f32, depth: u32, max_level: u32, symmetric: u32) -> Hit {
    let grid_u = 1u32 << depth;
    let grid = grid_u as f32;
    let r = make_ray(o, d, grid);
    let mut hit = Hit { cell: [0; 3], level: MISS, t: 0.0, axis: INSIDE, steps: 0 };
    let t0 = plane_t(&r, [0; 3]);
    let t1 = plane_t(&r, [grid_u; 3]);
    let mut t_in = t0[0].max(t0[1]).max(t0[2]);
    let t_out = t1[0].min(t1[1]).min(t1[2]);
    let mut axis = first_axis(u32::from(t0[0] == t_in) | u32::from(t0[1] == t_in) << 1 | u32::from(t0[2] == t_in) << 2);
    if t_in < 0.0 {
        t_in = 0.0;
        axis = INSIDE;
    }
    if t_in > t_out || t_in > t_max {
        return hit;
    }
    let target = max_level.clamp(1, depth);
    let brick_level = depth - 2;
    let mut stack_node = [0u32; STACK_DEPTH];
    let mut stack_slot = [0u32; STACK_DEPTH];
    let mut imap = IDENTITY_MAP ^ (r.mirror * SLOT_BIT0);
    let mut level = 0u32;
    let mut node = 0u32;
    let mut mask = 0u32;
    let mut w = 0u32;
    if symmetric != 0 {
        if brick_level > 0 {
            [node, mask, w] = tdag_root(words);
        } else {
            node = tdag_brick(0, 0);
        }
    }
    let mut p = [0u32; 3];
    let mut size = grid_u;
    let mut slot = first_child(&r, p, size >> 1, t_in);
    let mut steps = 0u32;
    'walk: loop {
        steps += 1;
        if steps > MAX_STEPS || t_in > t_max {
            break;
        }
        let half = size >> 1;
        let c = add_u(p, scale_u(slot_offset(slot), half));
        // A TDAG's map holds the mirror too.
        let mut stored = slot ^ r.mirror;
        if symmetric != 0 {
            stored = map_slot(imap, slot);
        }
        let (present, child) = if symmetric != 0 {
            tdag_child_of(words, level, node, mask, w, stored, brick_level)
        } else {
            child_of(words, level, node, stored, brick_level)
        };
        if present {
            if level + 1 == target {
                hit.level = target;
                hit.t = t_in;
                hit.axis = axis;
                hit.cell = [0, 1, 2].map(|a| if r.mirror >> a & 1 == 1 { grid_u - c[a] - half } else { c[a] });
                break;
            }
            stack_node[level as usize] = node;
            stack_slot[level as usize] = slot;
            node = child;
            if symmetric != 0 && level < brick_level {
                stack_slot[level as usize] = slot | mask << 3 | w << 11 | pack_map(imap) << 17;
                if level + 1 < brick_level {
                    imap = child_map(imap, child & 63);
                    [node, mask, w] = tdag_node(words, level + 1, child >> TDAG_SYMMETRY_BITS);
                } else {
                    // An oriented brick: stored as its parent sees it, no symmetry to compose.
                    node = tdag_brick(brick_level, child);
                }
            }
            p = c;
            size = half;
            level += 1;
            slot = first_child(&r, p, size >> 1, t_in);
            continue;
        }
        // Advance to the next child along the ray, leaving finished nodes.
        loop {
            let h = size >> 1;
            let cc = add_u(p, scale_u(slot_offset(slot), h));
            let t1c = plane_t(&r, cc.map(|x| x + h));
            let t_exit = t1c[0].min(t1c[1]).min(t1c[2]);
            let step =
                u32::from(t1c[0] == t_exit) | u32::from(t1c[1] == t_exit) << 1 | u32::from(t1c[2] == t_exit) << 2;
            if slot & step == 0 {
                slot |= step;
                t_in = t_exit;
                axis = first_axis(step);
                break;
            }
            if level == 0 {
                break 'walk;
            }
            level -= 1;
            size <<= 1;
            p = p.map(|x| x & !(size - 1));
            node = stack_node[level as usize];
            slot = stack_slot[level as usize];
            // Leaving a brick's octant keeps the brick's symmetry; above the bricks it was pushed.
            if symmetric != 0 && level < brick_level {
                mask = (slot >> 3) & 0xff;
                w = (slot >> 11) & 63;
                imap = unpack_map(slot >> 17);
                slot &= 7;
            }
        }
    }
    hit.steps = steps;
    hit
}

fn add_u(a: [u32; 3], b: [u32; 3]) -> [u32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale_u(a: [u32; 3], s: u32) -> [u32; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
