//! H.264 NAL units: Annex-B byte streams (start codes) and AVCC (length-prefixed) samples.

/// NAL unit type of a coded slice of an IDR picture.
pub(crate) const NAL_IDR: u8 = 5;
/// NAL unit type of a sequence parameter set.
pub(crate) const NAL_SPS: u8 = 7;
/// NAL unit type of a picture parameter set.
pub(crate) const NAL_PPS: u8 = 8;
/// NAL unit type of an access unit delimiter (not stored in MP4 samples).
pub(crate) const NAL_AUD: u8 = 9;

/// The `nal_unit_type` of a NAL unit (its first byte's low five bits); `None` if empty.
pub(crate) fn nal_type(nal: &[u8]) -> Option<u8> {
    nal.first().map(|b| b & 0x1f)
}

/// Splits an Annex-B byte stream into NAL units, without their start codes.
///
/// Both 3-byte (`00 00 01`) and 4-byte (`00 00 00 01`) start codes are recognised; zero bytes
/// before a start code (trailing zeros or the first byte of a 4-byte code) are dropped, as are
/// bytes before the first start code and empty units. Emulation prevention guarantees that
/// `00 00 01` never occurs inside a NAL unit.
pub(crate) fn split_annex_b(stream: &[u8]) -> Vec<&[u8]> {
    let mut starts = Vec::new();
    let mut i = 0;
    while i + 3 <= stream.len() {
        if stream[i] == 0 && stream[i + 1] == 0 && stream[i + 2] == 1 {
            starts.push(i);
            i += 3;
        } else {
            i += 1;
        }
    }
    let mut nals = Vec::with_capacity(starts.len());
    for (k, &start) in starts.iter().enumerate() {
        let end = starts.get(k + 1).copied().unwrap_or(stream.len());
        let mut nal = &stream[start + 3..end];
        while let [rest @ .., 0] = nal {
            nal = rest;
        }
        if !nal.is_empty() {
            nals.push(nal);
        }
    }
    nals
}

/// Appends `nal` to `out` in AVCC form: a 4-byte big-endian length, then the bytes.
///
/// Returns `false` (and appends nothing) if the unit is longer than `u32::MAX` bytes.
pub(crate) fn push_avcc(out: &mut Vec<u8>, nal: &[u8]) -> bool {
    let Ok(len) = u32::try_from(nal.len()) else {
        return false;
    };
    out.extend_from_slice(&len.to_be_bytes());
    out.extend_from_slice(nal);
    true
}

/// Splits an AVCC sample (4-byte big-endian lengths) into NAL units; `None` if a length runs
/// past the end of the sample.
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) fn split_avcc(mut sample: &[u8]) -> Option<Vec<&[u8]>> {
    let mut nals = Vec::new();
    while !sample.is_empty() {
        let (len, rest) = sample.split_first_chunk::<4>()?;
        let len = usize::try_from(u32::from_be_bytes(*len)).ok()?;
        if len > rest.len() {
            return None;
        }
        let (nal, rest) = rest.split_at(len);
        nals.push(nal);
        sample = rest;
    }
    Some(nals)
}

/// Appends `nal` to `out` with a 4-byte Annex-B start code.
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) fn push_annex_b(out: &mut Vec<u8>, nal: &[u8]) {
    out.extend_from_slice(&[0, 0, 0, 1]);
    out.extend_from_slice(nal);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annex_b_split_handles_3_and_4_byte_start_codes() {
        let stream = [
            0xAA, 0, 0, 0, 1, 0x67, 1, 2, 0, 0, 1, 0x68, 3, 0, 0, 0, 0, 1, 0x65, 0, 0, 3, 1,
        ];
        let nals = split_annex_b(&stream);
        assert_eq!(nals, vec![&[0x67, 1, 2][..], &[0x68, 3][..], &[0x65, 0, 0, 3, 1][..]]);
        assert_eq!(
            nals.iter().map(|n| nal_type(n)).collect::<Vec<_>>(),
            [Some(7), Some(8), Some(5)]
        );
        assert!(split_annex_b(&[0, 0, 1]).is_empty());
        assert!(split_annex_b(&[]).is_empty());
    }

    #[test]
    fn avcc_round_trip_and_truncation() {
        let mut sample = Vec::new();
        assert!(push_avcc(&mut sample, &[0x65, 1, 2, 3]));
        assert!(push_avcc(&mut sample, &[0x06]));
        assert_eq!(&sample[..4], &[0, 0, 0, 4]);
        assert_eq!(split_avcc(&sample).unwrap(), vec![&[0x65, 1, 2, 3][..], &[0x06][..]]);
        assert!(split_avcc(&sample[..sample.len() - 1]).is_none());
        assert!(split_avcc(&[0, 0]).is_none());
        let mut annex_b = Vec::new();
        for nal in split_avcc(&sample).unwrap() {
            push_annex_b(&mut annex_b, nal);
        }
        assert_eq!(split_annex_b(&annex_b), vec![&[0x65, 1, 2, 3][..], &[0x06][..]]);
    }
}
