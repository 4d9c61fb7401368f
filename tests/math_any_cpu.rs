//! `yaks::math` gives the same bits whichever build of the platform's maths library the CPU
//! selects. glibc picks its sines and exponentials when a program loads (with fused
//! multiply-adds where the CPU has them); `GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4`
//! makes it load the build a CPU without them gets. The test runs itself again under that
//! setting and compares a digest of many results.

use std::process::Command;

use yaks::math;

const CHILD: &str = "YAKS_MATH_DIGEST_CHILD";
const NO_FMA: &str = "glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4";

/// FNV-1a over the bits of `math`'s results on headings, small exponents and distances, and
/// (separately) over the standard library's, which call the platform's.
fn digests() -> (u64, u64) {
    let mut ours = Fnv::default();
    let mut platform = Fnv::default();
    for i in 0..400_000u32 {
        let t = f64::from(i) / 400_000.0;
        let a = (t - 0.5) * std::f64::consts::TAU;
        let (s, c) = math::sin_cos(a);
        let (sf, cf) = math::sin_cos_f32(a as f32);
        ours.add(&[s.to_bits(), c.to_bits(), math::exp(-8.0 * t).to_bits(), math::ln(t + 1e-3).to_bits()]);
        ours.add(&[math::atan2(s, c + 0.5).to_bits(), math::hypot(s, c + 0.5).to_bits()]);
        ours.add(&[
            u64::from(sf.to_bits()),
            u64::from(cf.to_bits()),
            u64::from(math::exp_f32(-8.0 * t as f32).to_bits()),
        ]);
        let (ps, pc) = platform_sin_cos(a);
        platform.add(&[ps.to_bits(), pc.to_bits()]);
    }
    (ours.0, platform.0)
}

#[allow(clippy::disallowed_methods)]
fn platform_sin_cos(a: f64) -> (f64, f64) {
    a.sin_cos()
}

struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn add(&mut self, words: &[u64]) {
        for w in words {
            for b in w.to_le_bytes() {
                self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
}

/// Run as a child: print the digests for the parent.
#[test]
fn digest_child() {
    if std::env::var_os(CHILD).is_some() {
        let (ours, platform) = digests();
        println!("DIGEST {ours:016x} {platform:016x}");
    }
}

#[test]
fn the_same_bits_with_the_maths_library_of_a_cpu_without_fma() {
    let me = std::env::current_exe().expect("the test binary's path");
    let out = Command::new(me)
        .args(["--exact", "digest_child", "--nocapture", "--test-threads", "1"])
        .env(CHILD, "1")
        .env("GLIBC_TUNABLES", NO_FMA)
        .output()
        .expect("the test binary runs again");
    let text = String::from_utf8_lossy(&out.stdout);
    // libtest prints the test's name on the same line, before the digest.
    let line =
        text.split("DIGEST ").nth(1).and_then(|l| l.lines().next()).unwrap_or_else(|| panic!("no digest in {text}"));
    let (ours, platform) = digests();
    let mut theirs = line.split(' ');
    assert_eq!(theirs.next(), Some(format!("{ours:016x}").as_str()), "yaks::math changed with the CPU's libm build");
    let same_platform = theirs.next() == Some(format!("{platform:016x}").as_str());
    // Informative only: on a CPU without FMA, or with another libm, both builds are one.
    println!("the platform's own sin_cos {} under {NO_FMA}", if same_platform { "agreed" } else { "differed" });
}
