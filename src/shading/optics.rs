//! Mirror reflection, refraction by Bec's formula, the Fresnel term of Haines and Möller
//! (SPEC.md's default; Schlick's approximation is not offered)
//! and Beer's law (SPEC.md §2). `i` is the incoming direction (towards the surface),
//! `n` the unit normal on the side the ray comes from (`i·n < 0`).

use crate::math::lanes::{Lanes, V3};
use crate::math::{Rgb, Vec3, powf};

/// `r = i − 2(n·i) n`.
#[inline]
pub fn reflect(i: Vec3, n: Vec3) -> Vec3 {
    reflect_lanes::<f32>(i.into(), n.into()).into()
}

/// [`reflect`] lane by lane.
#[inline(always)]
pub fn reflect_lanes<L: Lanes>(i: V3<L>, n: V3<L>) -> V3<L> {
    i - n.scale(L::splat(2.0) * n.dot(i))
}

/// Bec's refraction with `eta = n1/n2`: `c1 = −(i·n)`, `k = 1 + η²(c1² − 1)`;
/// `None` when `k < 0` (total internal reflection), else `t = η i + (η c1 − √k) n`.
#[inline]
pub fn refract(i: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let (t, total) = refract_lanes::<f32>(i.into(), n.into(), eta);
    (!total).then(|| t.into())
}

/// [`refract`] lane by lane: `t`, and the lanes of total internal reflection (whose `t`
/// means nothing).
#[inline(always)]
pub fn refract_lanes<L: Lanes>(i: V3<L>, n: V3<L>, eta: L) -> (V3<L>, L::Mask) {
    let c1 = -i.dot(n);
    let k = L::splat(1.0) + eta * eta * (c1 * c1 - L::splat(1.0));
    let t = i.scale(eta) + n.scale(eta * c1 - k.sqrt());
    (t, k.lt(L::splat(0.0)))
}

/// The unpolarised Fresnel reflectance of Haines and Möller: `c = v·h` (cosine of the
/// angle of incidence), `eta = n2/n1`, `g = √(η² + c² − 1)`,
/// `F = ½ (g−c)²/(g+c)² · (1 + ((c(g+c) − 1)/(c(g−c) + 1))²)`; 1 when `η² + c² − 1 < 0`
/// (total internal reflection).
#[inline]
pub fn fresnel(c: f32, eta: f32) -> f32 {
    fresnel_lanes(c, eta)
}

/// [`fresnel`] lane by lane.
#[inline(always)]
pub fn fresnel_lanes<L: Lanes>(c: L, eta: L) -> L {
    let one = L::splat(1.0);
    let g2 = eta * eta + c * c - one;
    let g = g2.sqrt();
    let a = (g - c) / (g + c);
    let b = (c * (g + c) - one) / (c * (g - c) + one);
    let f = L::splat(0.5) * a * a * (one + b * b);
    // `f.min(1)`, which is 1 for a NaN too.
    let f = L::select(f.lt(one), f, one);
    L::select(g2.lt(L::splat(0.0)), one, f)
}

/// A medium's filter colour, the share of light it passes per metre in each channel,
/// with what Beer's law raises it by: the logarithm of each channel, taken once
/// ([`powf::log2_of`]), so that only the power is left per ray.
#[derive(Clone, Copy, Debug)]
pub struct Filter {
    color: Rgb,
    /// The channels' distinct values, each once, first come first: the first
    /// `distinct` of them are used.
    values: [f32; 3],
    /// `log2` of each of `values`.
    log2: [f64; 3],
    distinct: usize,
    /// Which of `values` each channel has.
    channel: [usize; 3],
}

/// Filters are equal by their colours: the rest is derived from the colour (and a
/// derived comparison would find a filter unequal to itself, by the NaN `log2` of a 0).
impl PartialEq for Filter {
    fn eq(&self, other: &Filter) -> bool {
        self.color == other.color
    }
}

impl Filter {
    pub fn new(color: Rgb) -> Filter {
        let (mut values, mut distinct, mut channel) = ([0.0f32; 3], 0, [0; 3]);
        for (c, x) in color.to_array().into_iter().enumerate() {
            // By bits: a NaN is one value too, and 0 and −0 are two.
            let same = values[..distinct]
                .iter()
                .position(|v| v.to_bits() == x.to_bits());
            channel[c] = same.unwrap_or_else(|| {
                values[distinct] = x;
                distinct += 1;
                distinct - 1
            });
        }
        Filter {
            color,
            values,
            log2: values.map(powf::log2_of),
            distinct,
            channel,
        }
    }

    /// The colour passed per metre.
    pub fn color(&self) -> Rgb {
        self.color
    }

    /// Whether the medium passes all light in every channel (a filter of 1, 1, 1): then
    /// Beer's law leaves 1 whatever the distance, as `powf(1, y)` is 1 for every `y`.
    #[inline(always)]
    pub fn is_clear(&self) -> bool {
        self.color == Rgb::ONE
    }

    /// Beer's law: the share of light left after `distance` metres in the medium,
    /// `filter^distance` per channel, with `powf`'s bits ([`powf::powf`]): one lane of
    /// [`Filter::over_lanes`].
    #[inline]
    pub fn over(&self, distance: f32) -> Rgb {
        self.over_lanes::<f32>(true, distance).into()
    }

    /// [`Filter::over`] lane by lane, in the lanes `inside` (1 in the others): lane `i`
    /// is `filter^lengths[i]` per channel, [`powf::powf`]'s bits (`pow_with_log2` of the
    /// filter's `log2`, unrolled here over lanes and channels). The powers are taken in
    /// f64 lanes ([`powf::exp2`]; its table lookups vectorise as gathers), once for each
    /// distinct channel value (two for a red filter whose green and blue are alike), and
    /// again by `powf` only where that falls back.
    #[inline(always)]
    pub fn over_lanes<L: Lanes>(&self, inside: L::Mask, lengths: L) -> V3<L> {
        if self.is_clear() {
            return V3::broadcast(Rgb::ONE);
        }
        let n = L::WIDTH;
        // Lanes outside count a length of 0, whose power is 1 (or falls back, for a
        // channel of 0, and is replaced below).
        let mut length = [0.0f32; 16];
        L::select(inside, lengths, L::splat(0.0)).store(&mut length);
        // `y · log2 x` of every value and lane in one array, value after value, so that
        // one loop over it vectorises along the lanes. (A loop over the lanes within one
        // over the channels was vectorised across the channels, three lanes of a vector
        // in use and a scatter per lane to store the results.)
        let mut ylogx = [0.0f64; 3 * 16];
        for (k, &log2) in self.log2[..self.distinct].iter().enumerate() {
            for (y, &d) in ylogx[k * n..][..n].iter_mut().zip(&length) {
                *y = f64::from(d) * log2;
            }
        }
        let mut powers = [0.0f32; 3 * 16];
        let mut fallback = false;
        // Value by value, each a loop of `n`, fixed for the width.
        for k in 0..self.distinct {
            for (p, &y) in powers[k * n..][..n].iter_mut().zip(&ylogx[k * n..][..n]) {
                *p = powf::exp2(y);
                fallback |= !powf::in_range(y);
            }
        }
        if fallback {
            for (k, &value) in self.values[..self.distinct].iter().enumerate() {
                for (i, &d) in length[..n].iter().enumerate() {
                    if !powf::in_range(ylogx[k * n + i]) {
                        powers[k * n + i] = value.powf(d);
                    }
                }
            }
        }
        let channel = |c: usize| L::load(&powers[self.channel[c] * n..]);
        let powers = V3::new(channel(0), channel(1), channel(2));
        V3::select(inside, powers, V3::broadcast(Rgb::ONE))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wide::{f32x4, f32x8, f32x16};

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn fresnel_at_normal_incidence_is_the_reflectance_of_the_interface() {
        for eta in [1.33f32, 1.5, 2.4, 1.0 / 1.5] {
            let expected = ((eta - 1.0) / (eta + 1.0)).powi(2);
            assert!(close(fresnel(1.0, eta), expected, 1e-6), "eta {eta}");
        }
    }

    /// At every angle below the critical one, the term is the unpolarised reflectance
    /// of the Fresnel equations, the mean of the s- and p-polarised ones, found here
    /// from Snell's law in f64 (an approximation such as Schlick's agrees only at normal
    /// and grazing incidence: at 60° into glass it gives 0.070 for 0.089).
    #[test]
    fn fresnel_is_the_unpolarised_reflectance_at_every_angle() {
        for eta in [1.5f64, 1.33, 2.4, 1.0 / 1.5, 1.0 / 1.33] {
            for degrees in [0.0f64, 15.0, 30.0, 45.0, 60.0, 75.0, 85.0] {
                let (cos_i, sin_i) = (degrees.to_radians().cos(), degrees.to_radians().sin());
                let sin_t = sin_i / eta;
                if sin_t >= 1.0 {
                    continue; // beyond the critical angle: the next test
                }
                let cos_t = (1.0 - sin_t * sin_t).sqrt();
                let rs = ((cos_i - eta * cos_t) / (cos_i + eta * cos_t)).powi(2);
                let rp = ((cos_t - eta * cos_i) / (cos_t + eta * cos_i)).powi(2);
                let expected = (rs + rp) / 2.0;
                let got = fresnel(cos_i as f32, eta as f32) as f64;
                assert!(
                    (got - expected).abs() < 2e-6,
                    "eta {eta}, {degrees}°: {got} for {expected}"
                );
            }
        }
        let at_60 = fresnel(0.5, 1.5);
        assert!(close(at_60, 0.0892, 1e-4), "{at_60}");
    }

    #[test]
    fn fresnel_tends_to_one_at_grazing_incidence() {
        assert!(close(fresnel(1e-4, 1.5), 1.0, 1e-3));
        assert!(fresnel(0.05, 1.5) > fresnel(0.5, 1.5));
    }

    #[test]
    fn fresnel_is_one_beyond_the_critical_angle() {
        // Glass → air: sin θc = 1/1.5.
        let critical = (1.0f32 / 1.5).asin();
        let just_below = (critical - 1e-3).cos();
        let just_above = (critical + 1e-3).cos();
        assert!(fresnel(just_below, 1.0 / 1.5) < 1.0);
        assert_eq!(fresnel(just_above, 1.0 / 1.5), 1.0);
    }

    #[test]
    fn reflection_mirrors_about_the_normal() {
        let i = Vec3::new(1.0, -1.0, 0.0).normalize();
        let r = reflect(i, Vec3::Y);
        assert!((r - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn refraction_obeys_snell() {
        for (deg, n1, n2) in [
            (30.0f32, 1.0f32, 1.5f32),
            (60.0, 1.0, 1.33),
            (20.0, 1.5, 1.0),
        ] {
            let theta1 = deg.to_radians();
            let i = Vec3::new(theta1.sin(), -theta1.cos(), 0.0);
            let t = refract(i, Vec3::Y, n1 / n2).unwrap();
            assert!(close(t.length(), 1.0, 1e-6), "refracted direction is unit");
            let sin2 = t.x; // the tangential part of a unit vector below the surface
            assert!(t.y < 0.0);
            assert!(close(n1 * theta1.sin(), n2 * sin2, 1e-6), "{deg}°");
        }
    }

    #[test]
    fn total_internal_reflection_exactly_where_snell_says() {
        let critical = (1.0f32 / 1.5).asin();
        let ray = |theta: f32| Vec3::new(theta.sin(), -theta.cos(), 0.0);
        assert!(refract(ray(critical - 1e-3), Vec3::Y, 1.5).is_some());
        assert!(refract(ray(critical + 1e-3), Vec3::Y, 1.5).is_none());
        // Entering the denser medium never reflects totally.
        assert!(refract(ray(89.9f32.to_radians()), Vec3::Y, 1.0 / 1.5).is_some());
    }

    /// Every channel is `powf`'s, a clear one's too, and an opaque one's.
    #[test]
    fn beer_is_powf_in_every_channel() {
        let filters = [0.95, 0.25, 1.0, 0.0, 0.5, 0.9999];
        let distances = [0.0, -0.0, 0.3, 1.0, 2.75, 40.0, f32::INFINITY, f32::NAN];
        for (&x, &y) in filters.iter().zip(filters.iter().rev()) {
            for &z in &filters {
                for d in distances {
                    let got = Filter::new(Rgb::new(x, y, z))
                        .over(d)
                        .to_array()
                        .map(f32::to_bits);
                    let want = [x, y, z].map(|f: f32| f.powf(d).to_bits());
                    assert_eq!(got, want, "{x} {y} {z} {d}");
                }
            }
        }
        // A clear medium: 1 at every distance, as powf gives.
        let clear = Filter::new(Rgb::ONE);
        assert!(clear.is_clear() && !Filter::new(Rgb::new(1.0, 1.0, 0.9999)).is_clear());
        for d in distances
            .into_iter()
            .chain([-1.0, -0.3, f32::NEG_INFINITY, 1e30])
        {
            let want = 1.0f32.powf(d).to_bits();
            assert_eq!(clear.over(d).to_array().map(f32::to_bits), [want; 3], "{d}");
        }
    }

    #[test]
    fn beer_attenuates_per_metre() {
        let f = Filter::new(Rgb::new(0.5, 1.0, 0.25));
        assert_eq!(f.over(0.0), Rgb::ONE);
        assert!((f.over(2.0) - Rgb::new(0.25, 1.0, 0.0625)).length() < 1e-6);
    }

    /// Each lane inside is [`Filter::over`], each outside 1, also where `powf` is taken
    /// again (an underflow, a NaN, a filter of 0).
    #[test]
    fn over_lanes_is_each_lanes_over() {
        let filters = [
            Filter::new(Rgb::new(0.95, 0.25, 0.25)),
            Filter::new(Rgb::new(0.0, 1.0, 0.5)),
            Filter::new(Rgb::ONE),
        ];
        let lengths = [
            0.0,
            0.3,
            1.7,
            2.75,
            40.0,
            200.0,
            f32::INFINITY,
            f32::NAN,
            -0.0,
            9.5,
            0.01,
            3.0,
            1e-20,
            7.25,
            0.5,
            12.0,
        ];
        let inside: [f32; 16] = std::array::from_fn(|i| if i % 5 != 3 { 1.0 } else { 0.0 });
        let mask = <f32x16 as Lanes>::eq(f32x16::new(inside), f32x16::splat(1.0));
        for f in &filters {
            let got = f.over_lanes::<f32x16>(mask, f32x16::new(lengths));
            let got = [got.x, got.y, got.z].map(|c| c.to_array());
            for i in 0..16 {
                // `powf`'s bits per channel: the definition, not `over` (one lane of this).
                let want = if inside[i] == 1.0 {
                    let c = f.color();
                    let pow = |x: f32| crate::math::powf::powf(x, lengths[i]);
                    Rgb::new(pow(c[0]), pow(c[1]), pow(c[2]))
                } else {
                    Rgb::ONE
                };
                for c in 0..3 {
                    assert_eq!(
                        got[c][i].to_bits(),
                        want[c].to_bits(),
                        "lane {i}, channel {c}"
                    );
                }
            }
            // Narrower lanes are the first lanes of those, in every channel (each width
            // lays its channels out at its own stride).
            fn first<L: Lanes>(f: &Filter, lengths: &[f32], inside: &[f32]) -> [Vec<u32>; 3] {
                let mask = L::load(inside).eq(L::splat(1.0));
                let got = f.over_lanes::<L>(mask, L::load(lengths));
                [got.x, got.y, got.z].map(|c| {
                    let mut lanes = [0.0f32; 16];
                    c.store(&mut lanes);
                    lanes[..L::WIDTH].iter().map(|x| x.to_bits()).collect()
                })
            }
            let four = first::<f32x4>(f, &lengths, &inside);
            let eight = first::<f32x8>(f, &lengths, &inside);
            for c in 0..3 {
                let bits = got[c].map(f32::to_bits);
                assert_eq!(four[c], bits[..4], "4 lanes, channel {c}");
                assert_eq!(eight[c], bits[..8], "8 lanes, channel {c}");
            }
        }
    }
}
