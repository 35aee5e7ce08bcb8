//! The plan id: one number that changes whenever the stored items change, so a companion or a
//! ground station can tell by MISSION_CURRENT.mission_id (and MISSION_COUNT / MISSION_ACK
//! `opaque_id`) that the plan it holds is stale, as MAVLink's mission checksum is meant to.
//!
//! It is the CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) over each item's frame (u8),
//! command (u16), autocontinue (u8), param1..4 (f32), x, y (i32) and z (f32), little-endian, in
//! order: the fields that define the plan. 0 means "no plan" (no items); a CRC that happens
//! to be 0 is reported as 0xFFFFFFFF.

use crate::item::WireItem;

/// The id of a plan made of `items` (home excluded).
pub fn plan_id<'a>(items: impl IntoIterator<Item = &'a WireItem>) -> u32 {
    let mut crc = Crc32::default();
    let mut any = false;
    for w in items {
        any = true;
        crc.update(&[w.frame]);
        crc.update(&w.command.to_le_bytes());
        crc.update(&[w.autocontinue]);
        for p in w.params {
            crc.update(&p.to_le_bytes());
        }
        crc.update(&w.x.to_le_bytes());
        crc.update(&w.y.to_le_bytes());
        crc.update(&w.z.to_le_bytes());
    }
    match (any, crc.finish()) {
        (false, _) => 0,
        (true, 0) => u32::MAX,
        (true, c) => c,
    }
}

/// CRC-32 (IEEE), bit by bit: plans are a few hundred bytes.
struct Crc32(u32);

impl Default for Crc32 {
    fn default() -> Self {
        Self(0xFFFF_FFFF)
    }
}

impl Crc32 {
    fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u32;
            for _ in 0..8 {
                let mask = (self.0 & 1).wrapping_neg();
                self.0 = (self.0 >> 1) ^ (0xEDB8_8320 & mask);
            }
        }
    }

    fn finish(&self) -> u32 {
        !self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_of_the_standard_check_string() {
        let mut c = Crc32::default();
        c.update(b"123456789");
        assert_eq!(c.finish(), 0xCBF4_3926);
    }

    #[test]
    fn the_id_follows_the_items() {
        let a = WireItem {
            command: 16,
            frame: 6,
            params: [0.0; 4],
            x: -353_632_610,
            y: 1_491_652_300,
            z: 0.0,
            autocontinue: 1,
        };
        let mut b = a.clone();
        b.x += 1;
        assert_eq!(plan_id([]), 0);
        assert_ne!(plan_id([&a]), 0);
        assert_eq!(plan_id([&a, &b]), plan_id([&a.clone(), &b.clone()]));
        assert_ne!(plan_id([&a, &b]), plan_id([&b, &a]));
        assert_ne!(plan_id([&a]), plan_id([&b]));
    }
}
