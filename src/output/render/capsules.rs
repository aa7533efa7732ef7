//! Rods drawn as capsules into an RGB image, seen along an axis or from an isometric corner.
//!
//! Under an orthographic view a spherocylinder (the points within `R` of its segment) projects
//! exactly onto the points within `R` of its projected segment: a 2-D capsule. Each is filled
//! with its colour, shaded as a cylinder across its width (`0.7 + 0.3 √(1 − (d/R)²)` at distance
//! `d` from the segment, so rods read as solid), outlined in a darker tone, and antialiased by
//! its coverage of each pixel (`R + ½ − d`, clamped to [0, 1], in pixels). They are painted
//! farthest first, so nearer rods cover farther ones.

use glam::{DVec2, DVec3};

/// How the bed is looked at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum View {
    /// Along +y: x to the right, z up (the paper's Figs. 4 and 6).
    Xz,
    /// Along −x: y to the right, z up.
    Yz,
    /// From the corner (−x, −y, +z) side, 45° round z and 30° down.
    Iso,
}

impl View {
    /// The screen axes: right, up, and the viewing direction (into the picture), orthonormal.
    pub fn basis(self) -> [DVec3; 3] {
        match self {
            Self::Xz => [DVec3::X, DVec3::Z, DVec3::Y],
            Self::Yz => [DVec3::Y, DVec3::Z, -DVec3::X],
            Self::Iso => {
                let (s, c) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
                let right = DVec3::new(1.0, -1.0, 0.0).normalize();
                let forward = DVec3::new(c / 2f64.sqrt(), c / 2f64.sqrt(), -s);
                let up = right.cross(forward).normalize();
                [right, up, forward]
            }
        }
    }

    /// A point's screen coordinates (m) and depth (m, larger is farther).
    pub fn project(self, p: DVec3) -> (DVec2, f64) {
        let [right, up, forward] = self.basis();
        (DVec2::new(p.dot(right), p.dot(up)), p.dot(forward))
    }
}

/// One rod to draw: its segment's ends in screen metres, its depth and its colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    /// One end of the projected segment (m).
    pub a: DVec2,
    /// The other end (m).
    pub b: DVec2,
    /// Depth of the centre (m, larger is farther).
    pub depth: f64,
    /// Fill colour.
    pub colour: [u8; 3],
}

/// A region of an RGB image (row-major, 3 bytes per pixel, `width` pixels per row) showing the
/// screen rectangle `[u0, u1] × [v0, v1]` (m) at `scale` pixels per metre, `v` up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Canvas {
    /// Image width (pixels).
    pub width: usize,
    /// Pixel column of `u0`, and row of `v1` (the top).
    pub origin: (f64, f64),
    /// Screen rectangle's lower-left corner (m).
    pub low: DVec2,
    /// Pixels per metre.
    pub scale: f64,
    /// Pixel rectangle drawn into: columns `[x0, x1)`, rows `[y0, y1)`.
    pub clip: (usize, usize, usize, usize),
    /// Screen rectangle's upper edge `v1` (m).
    pub top: f64,
}

impl Canvas {
    /// The pixel position of screen point `p`.
    fn pixel(&self, p: DVec2) -> DVec2 {
        DVec2::new(
            self.origin.0 + (p.x - self.low.x) * self.scale,
            self.origin.1 + (self.top - p.y) * self.scale,
        )
    }
}

/// Distance from `p` to the segment `a b`.
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let length = ab.length_squared();
    let t = if length > 0.0 {
        ((p - a).dot(ab) / length).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + t * ab)).length()
}

fn blend(pixel: &mut [u8], colour: [f64; 3], coverage: f64) {
    for (c, v) in pixel.iter_mut().zip(colour) {
        *c = (f64::from(*c) * (1.0 - coverage) + v * coverage).round().clamp(0.0, 255.0) as u8;
    }
}

/// Paint `capsules` of radius `radius` (m) into `rgb`, farthest first.
pub fn paint(rgb: &mut [u8], canvas: &Canvas, capsules: &mut [Capsule], radius: f64) {
    capsules.sort_by(|p, q| q.depth.total_cmp(&p.depth));
    let r = (radius * canvas.scale).max(0.75);
    let (x0, x1, y0, y1) = canvas.clip;
    for capsule in capsules.iter() {
        let (a, b) = (canvas.pixel(capsule.a), canvas.pixel(capsule.b));
        let low = a.min(b) - DVec2::splat(r + 1.0);
        let high = a.max(b) + DVec2::splat(r + 1.0);
        let columns = (low.x.floor().max(x0 as f64) as usize)..(high.x.ceil().min(x1 as f64).max(0.0) as usize);
        let rows = (low.y.floor().max(y0 as f64) as usize)..(high.y.ceil().min(y1 as f64).max(0.0) as usize);
        let fill = capsule.colour.map(f64::from);
        for y in rows {
            for x in columns.clone() {
                let d = segment_distance(DVec2::new(x as f64 + 0.5, y as f64 + 0.5), a, b);
                let coverage = (r + 0.5 - d).clamp(0.0, 1.0);
                if coverage <= 0.0 {
                    continue;
                }
                let across = (d / r).min(1.0);
                let shade = if r - d < 1.0 {
                    0.45
                } else {
                    0.7 + 0.3 * (1.0 - across * across).sqrt()
                };
                let index = 3 * (y * canvas.width + x);
                blend(&mut rgb[index..index + 3], fill.map(|c| c * shade), coverage);
            }
        }
    }
}

/// Draw the segment `a b` (screen metres) one pixel wide in `colour`: the box's edges.
pub fn line(rgb: &mut [u8], canvas: &Canvas, a: DVec2, b: DVec2, colour: [u8; 3]) {
    let (x0, x1, y0, y1) = canvas.clip;
    let (pa, pb) = (canvas.pixel(a), canvas.pixel(b));
    let steps = (pb - pa).length().ceil().max(1.0) as usize;
    for s in 0..=steps {
        let p = pa + (pb - pa) * (s as f64 / steps as f64);
        let (x, y) = (p.x.floor(), p.y.floor());
        if x >= x0 as f64 && x < x1 as f64 && y >= y0 as f64 && y < y1 as f64 {
            let index = 3 * (y as usize * canvas.width + x as usize);
            rgb[index..index + 3].copy_from_slice(&colour);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each view's basis is orthonormal and right-handed in the sense used: right × up points out
    /// of the picture, towards the viewer.
    #[test]
    fn view_bases_are_orthonormal() {
        for view in [View::Xz, View::Yz, View::Iso] {
            let [r, u, f] = view.basis();
            for (p, q) in [(r, u), (u, f), (f, r)] {
                assert!(p.dot(q).abs() < 1e-12, "{view:?}");
            }
            for v in [r, u, f] {
                assert!((v.length() - 1.0).abs() < 1e-12, "{view:?}");
            }
            assert!((r.cross(u) + f).length() < 1e-12, "{view:?}: right × up = −forward");
        }
    }

    fn canvas(size: usize) -> Canvas {
        Canvas {
            width: size,
            origin: (0.0, 0.0),
            low: DVec2::ZERO,
            scale: size as f64,
            clip: (0, size, 0, size),
            top: 1.0,
        }
    }

    /// A horizontal capsule covers the pixels within its radius of its segment and no others,
    /// and a nearer capsule painted over a farther one hides it where they overlap.
    #[test]
    fn capsules_cover_their_stadium_nearest_on_top() {
        let size = 100;
        let mut rgb = vec![255u8; size * size * 3];
        let red = Capsule {
            a: DVec2::new(0.3, 0.5),
            b: DVec2::new(0.7, 0.5),
            depth: 2.0,
            colour: [255, 0, 0],
        };
        let blue = Capsule {
            a: DVec2::new(0.5, 0.2),
            b: DVec2::new(0.5, 0.8),
            depth: 1.0,
            colour: [0, 0, 255],
        };
        paint(&mut rgb, &canvas(size), &mut [blue, red], 0.05);
        let at = |x: usize, y: usize| &rgb[3 * (y * size + x)..3 * (y * size + x) + 3];
        assert_eq!(at(5, 5), [255, 255, 255], "far from both");
        assert!(at(35, 50)[0] > 100 && at(35, 50)[2] == 0, "inside red only: {:?}", at(35, 50));
        assert!(
            at(50, 50)[2] > 100 && at(50, 50)[0] == 0,
            "the nearer blue on top: {:?}",
            at(50, 50)
        );
        assert_eq!(at(80, 50), [255, 255, 255], "beyond red's cap (0.7 + 0.05)");
        assert!(at(74, 50)[0] > 0 && at(74, 50)[1] < 255, "inside red's cap");
    }
}
