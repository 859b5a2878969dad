//! Daylight-planning metrics computed with the exact method: the vertical sky component
//! ([`vsc`], BR 209). The other metrics of issue 13 (no-sky line, sky factor, EN 17037,
//! compare, sunlight) are not implemented yet.

pub mod vsc;
