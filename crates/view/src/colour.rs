//! Colours: sRGB bytes with an alpha, the viridis scale of the validator's figures, and the
//! conversion to glTF's linear factors.

/// An sRGB colour with an alpha (255: opaque).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rgba {
    /// Red (sRGB).
    pub r: u8,
    /// Green (sRGB).
    pub g: u8,
    /// Blue (sRGB).
    pub b: u8,
    /// Opacity (255: opaque).
    pub a: u8,
}

impl Rgba {
    /// An opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Rgba {
        Rgba { r, g, b, a: 255 }
    }

    /// This colour with opacity `a`.
    pub const fn with_alpha(self, a: u8) -> Rgba {
        Rgba { a, ..self }
    }

    /// The linear factors glTF stores (`baseColorFactor`, `COLOR_0`): the sRGB transfer function
    /// undone for red, green and blue; alpha as it is.
    pub fn linear(self) -> [f32; 4] {
        let f = |c: u8| {
            let c = f64::from(c) / 255.0;
            (if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }) as f32
        };
        [f(self.r), f(self.g), f(self.b), f32::from(self.a) / 255.0]
    }
}

/// Viridis (matplotlib's perceptually uniform map), linear between nine stops; `v` in `[0, 1]`
/// (clamped). The scale of the validator's coverage figures.
pub fn viridis(v: f64) -> Rgba {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let x = v.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let t = x - i as f64;
    let lerp = |a: u8, b: u8| (f64::from(a) + t * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    Rgba::rgb(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// The colour of a reachability index of 0 (no reachable orientation) in the figures and views.
pub const UNREACHABLE: Rgba = Rgba::rgb(215, 215, 215);

/// The figures' and views' colour of reachability index `v` (the share of a node's orientations
/// reachable, in `[0, 1]`): [`UNREACHABLE`] for 0, else [`viridis`].
pub fn reachability_colour(v: f64) -> Rgba {
    if v <= 0.0 { UNREACHABLE } else { viridis(v) }
}

#[cfg(test)]
mod unit {
    use super::*;

    #[test]
    fn linear_factors_follow_the_srgb_curve() {
        // The curve's published anchors: 0 → 0, 255 → 1, sRGB 0.5 → 0.214.
        assert_eq!(Rgba::rgb(0, 255, 0).linear(), [0.0, 1.0, 0.0, 1.0]);
        let mid = Rgba::rgb(128, 128, 128).with_alpha(51).linear();
        assert!((mid[0] - 0.2158605).abs() < 1e-6, "{mid:?}");
        assert!((mid[3] - 0.2).abs() < 1e-7);
    }

    #[test]
    fn viridis_ends_on_its_stops() {
        assert_eq!(viridis(0.0), Rgba::rgb(68, 1, 84));
        assert_eq!(viridis(1.0), Rgba::rgb(253, 231, 37));
        assert_eq!(viridis(2.0), viridis(1.0));
        assert_eq!(viridis(0.5), Rgba::rgb(33, 144, 141));
    }
}
