//! A pointer the compiler cannot see through, for `soa`'s fold: an `unsafe` that needs no CPU
//! feature, kept inside `simd` with the rest of the read's.

/// A copy of `v`, read through a pointer that has passed through an empty `asm!` statement,
/// so that the compiler no longer knows where it points (see `soa`'s fold): the same
/// load, without `black_box`'s trip through the stack. Any architecture with general
/// registers has the statement; it emits no instruction.
#[inline(always)]
#[allow(
    clippy::pointers_in_nomem_asm_block,
    reason = "the statement only passes the pointer through, it reads nothing"
)]
pub(in crate::sim::sensor::geometric) fn read<const W: usize>(v: &[f32; W]) -> [f32; W] {
    let mut p: *const [f32; W] = v;
    // SAFETY: the template is a comment, so `p` leaves the statement as it entered it, a
    // pointer from the reference `v`: aligned, and valid for reads while `v` is borrowed,
    // which it is until the copy is made. The statement touches no memory, no stack and no
    // flags, as its options say.
    unsafe {
        std::arch::asm!("/* {0} */", inout(reg) p, options(pure, nomem, nostack, preserves_flags));
        *p
    }
}
