#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    forcectl_fuzz::entries::fll(data);
});
