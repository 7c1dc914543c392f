//! The `ARROW:schema` entry of a Parquet sweep table: the table's Arrow schema with a
//! `unit` metadata entry on each field that has one, so that pyarrow, pandas and polars
//! show the units per column (`pq.read_schema(f).field("M_L").metadata == {b"unit":
//! b"kg"}`). Parquet's low-level writer has no per-field metadata; Arrow readers take it
//! from this entry, which Arrow's own Parquet writer stores the same way: the base64 of
//! an Arrow IPC message (`0xFFFFFFFF`, the flatbuffer's length, the flatbuffer) whose
//! header is the `Schema` table of Arrow's `Schema.fbs` (format version V5).
//!
//! The flatbuffer is written back to front, as flatbuffers' own builders do: every
//! object is prepended, so an offset always points to an object written before it
//! (at a higher address), and alignments are counted from the end of the buffer, whose
//! length is finally made a multiple of 8.

/// The Arrow type of a sweep table column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ArrowType {
    /// A signed 64-bit integer (`run`).
    Int64,
    /// A double (the varied parameters and the metrics).
    Float64,
    /// A UTF-8 string (`status`, the pass columns, `message`).
    Utf8,
}

/// One field of the schema: name, type, whether it may be null, its unit (none: no
/// metadata).
pub(crate) struct ArrowField<'a> {
    pub name: &'a str,
    pub ty: ArrowType,
    pub nullable: bool,
    pub unit: Option<&'a str>,
}

/// A flatbuffer under construction, back to front: `d` is the buffer's tail, and a
/// position is a distance from the end.
struct Builder {
    d: Vec<u8>,
}

/// A field of a table being written.
enum Slot {
    U8(u8),
    I16(i16),
    I32(i32),
    I64(i64),
    /// An object written before (its position).
    Offset(usize),
}

impl Builder {
    fn prepend(&mut self, bytes: &[u8]) {
        self.d.splice(0..0, bytes.iter().copied());
    }

    /// Zero padding so that `extra` more bytes end on a multiple of `align`.
    fn align(&mut self, align: usize, extra: usize) {
        let pad = (align - (self.d.len() + extra) % align) % align;
        self.prepend(&vec![0; pad]);
    }

    /// An unsigned offset to the object at `pos`, from where it is stored.
    fn offset(&mut self, pos: usize) {
        self.align(4, 4);
        let here = self.d.len() + 4;
        self.prepend(&((here - pos) as u32).to_le_bytes());
    }

    fn string(&mut self, s: &str) -> usize {
        self.align(4, s.len() + 1);
        self.prepend(&[0]);
        self.prepend(s.as_bytes());
        self.prepend(&(s.len() as u32).to_le_bytes());
        self.d.len()
    }

    /// A vector of offsets to objects written before.
    fn vector(&mut self, items: &[usize]) -> usize {
        self.align(4, 4 * items.len());
        for &p in items.iter().rev() {
            self.offset(p);
        }
        self.prepend(&(items.len() as u32).to_le_bytes());
        self.d.len()
    }

    /// A table with the given fields (by slot number) and its vtable just before it.
    fn table(&mut self, slots: &[(usize, Slot)]) -> usize {
        let end = self.d.len();
        let mut at = Vec::with_capacity(slots.len());
        for (id, s) in slots {
            match *s {
                Slot::U8(v) => self.prepend(&[v]),
                Slot::I16(v) => {
                    self.align(2, 2);
                    self.prepend(&v.to_le_bytes());
                }
                Slot::I32(v) => {
                    self.align(4, 4);
                    self.prepend(&v.to_le_bytes());
                }
                Slot::I64(v) => {
                    self.align(8, 8);
                    self.prepend(&v.to_le_bytes());
                }
                Slot::Offset(p) => self.offset(p),
            }
            at.push((*id, self.d.len()));
        }
        self.align(4, 4);
        self.prepend(&[0; 4]); // the table's offset to its vtable, set below
        let table = self.d.len();
        let n_slots = slots.iter().map(|(id, _)| id + 1).max().unwrap_or(0);
        let mut vt = vec![0u16; 2 + n_slots];
        vt[0] = (2 * vt.len()) as u16;
        vt[1] = (table - end) as u16;
        for (id, pos) in at {
            vt[2 + id] = (table - pos) as u16;
        }
        let bytes: Vec<u8> = vt.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.prepend(&bytes);
        let vtable = self.d.len();
        let k = self.d.len() - table;
        self.d[k..k + 4].copy_from_slice(&((vtable - table) as i32).to_le_bytes());
        table
    }

    /// The finished buffer with `root` as its root table.
    fn finish(mut self, root: usize) -> Vec<u8> {
        self.align(8, 4);
        self.offset(root);
        self.d
    }
}

fn key_value(b: &mut Builder, key: &str, value: &str) -> usize {
    let v = b.string(value);
    let k = b.string(key);
    b.table(&[(0, Slot::Offset(k)), (1, Slot::Offset(v))])
}

/// The Arrow IPC message of the schema with `fields` and the schema-level key-value
/// `metadata` (the flatbuffer with its continuation marker and length), before base64.
/// Arrow readers take the schema's metadata from here rather than from the Parquet
/// file's key-value metadata once this entry is present, so it repeats those pairs.
pub(crate) fn schema_message(fields: &[ArrowField<'_>], metadata: &[(&str, &str)]) -> Vec<u8> {
    let mut b = Builder { d: Vec::new() };
    let kvs: Vec<usize> = metadata
        .iter()
        .map(|(k, v)| key_value(&mut b, k, v))
        .collect();
    let schema_meta = b.vector(&kvs);
    let mut offsets = Vec::with_capacity(fields.len());
    for f in fields {
        let meta = f.unit.map(|u| {
            let kv = key_value(&mut b, "unit", u);
            b.vector(&[kv])
        });
        let children = b.vector(&[]);
        // Type union: Int = 2, FloatingPoint = 3, Utf8 = 5
        let (tag, ty) = match f.ty {
            ArrowType::Int64 => (2, b.table(&[(0, Slot::I32(64)), (1, Slot::U8(1))])),
            ArrowType::Float64 => (3, b.table(&[(0, Slot::I16(2))])), // DOUBLE
            ArrowType::Utf8 => (5, b.table(&[])),
        };
        let name = b.string(f.name);
        let mut slots = vec![
            (0, Slot::Offset(name)),
            (1, Slot::U8(u8::from(f.nullable))),
            (2, Slot::U8(tag)),
            (3, Slot::Offset(ty)),
            (5, Slot::Offset(children)),
        ];
        if let Some(m) = meta {
            slots.push((6, Slot::Offset(m)));
        }
        offsets.push(b.table(&slots));
    }
    let fields_vec = b.vector(&offsets);
    // Schema: endianness Little (0), fields
    let schema = b.table(&[
        (0, Slot::I16(0)),
        (1, Slot::Offset(fields_vec)),
        (2, Slot::Offset(schema_meta)),
    ]);
    // Message: version V5 (4), header type Schema (1), header, body length 0
    let message = b.table(&[
        (0, Slot::I16(4)),
        (1, Slot::U8(1)),
        (2, Slot::Offset(schema)),
        (3, Slot::I64(0)),
    ]);
    let fb = b.finish(message);
    let mut out = Vec::with_capacity(fb.len() + 8);
    out.extend_from_slice(&[0xff; 4]);
    out.extend_from_slice(&(fb.len() as u32).to_le_bytes());
    out.extend_from_slice(&fb);
    out
}

/// Standard base64 with padding (RFC 4648), as Arrow stores the schema.
pub(crate) fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(c.get(1).copied().unwrap_or(0)) << 8)
            | u32::from(c.get(2).copied().unwrap_or(0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        // RFC 4648, section 10
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    /// A reader of the flatbuffer written from the format's rules alone (root offset,
    /// vtables, offsets relative to where they are stored), independent of the builder.
    struct Reader<'a>(&'a [u8]);

    impl Reader<'_> {
        fn u32(&self, p: usize) -> usize {
            u32::from_le_bytes(self.0[p..p + 4].try_into().unwrap()) as usize
        }
        fn u16(&self, p: usize) -> usize {
            u16::from_le_bytes(self.0[p..p + 2].try_into().unwrap()) as usize
        }
        /// Address of field `id` of the table at `t`, if present.
        fn field(&self, t: usize, id: usize) -> Option<usize> {
            let so = i32::from_le_bytes(self.0[t..t + 4].try_into().unwrap());
            let vt = (t as i64 - i64::from(so)) as usize;
            let vt_len = self.u16(vt);
            let at = 4 + 2 * id;
            if at + 2 > vt_len {
                return None;
            }
            let off = self.u16(vt + at);
            (off != 0).then_some(t + off)
        }
        fn deref(&self, p: usize) -> usize {
            p + self.u32(p)
        }
        fn string(&self, p: usize) -> &str {
            let s = self.deref(p);
            let n = self.u32(s);
            assert_eq!(self.0[s + 4 + n], 0, "NUL terminated");
            std::str::from_utf8(&self.0[s + 4..s + 4 + n]).unwrap()
        }
        fn vector(&self, p: usize) -> Vec<usize> {
            let v = self.deref(p);
            (0..self.u32(v))
                .map(|k| self.deref(v + 4 + 4 * k))
                .collect()
        }
    }

    #[test]
    fn schema_message_reads_back_field_by_field() {
        let fields = [
            ArrowField {
                name: "run",
                ty: ArrowType::Int64,
                nullable: false,
                unit: None,
            },
            ArrowField {
                name: "M_L",
                ty: ArrowType::Float64,
                nullable: true,
                unit: Some("kg"),
            },
            ArrowField {
                name: "status",
                ty: ArrowType::Utf8,
                nullable: true,
                unit: None,
            },
            ArrowField {
                name: "final(x)",
                ty: ArrowType::Float64,
                nullable: true,
                unit: Some("m"),
            },
        ];
        let m = schema_message(
            &fields,
            &[("unit:M_L", "kg"), ("powerbond:header", "# x\n")],
        );
        assert_eq!(&m[..4], &[0xff; 4]);
        let len = u32::from_le_bytes(m[4..8].try_into().unwrap()) as usize;
        assert_eq!(len, m.len() - 8);
        assert_eq!(len % 8, 0, "the metadata is padded to 8 bytes");
        let r = Reader(&m[8..]);
        let msg = r.u32(0);
        assert_eq!(r.u16(r.field(msg, 0).unwrap()), 4, "version V5");
        assert_eq!(r.0[r.field(msg, 1).unwrap()], 1, "a Schema message");
        let schema = r.deref(r.field(msg, 2).unwrap());
        let fs = r.vector(r.field(schema, 1).unwrap());
        assert_eq!(fs.len(), fields.len());
        let meta: Vec<(&str, &str)> = r
            .vector(r.field(schema, 2).unwrap())
            .iter()
            .map(|kv| {
                (
                    r.string(r.field(*kv, 0).unwrap()),
                    r.string(r.field(*kv, 1).unwrap()),
                )
            })
            .collect();
        assert_eq!(meta, [("unit:M_L", "kg"), ("powerbond:header", "# x\n")]);
        for (f, want) in fs.iter().zip(&fields) {
            assert_eq!(r.string(r.field(*f, 0).unwrap()), want.name);
            assert_eq!(r.0[r.field(*f, 1).unwrap()] != 0, want.nullable);
            let tag = r.0[r.field(*f, 2).unwrap()];
            let ty = r.deref(r.field(*f, 3).unwrap());
            match want.ty {
                ArrowType::Int64 => {
                    assert_eq!(tag, 2);
                    assert_eq!(r.u32(r.field(ty, 0).unwrap()), 64);
                    assert_eq!(r.0[r.field(ty, 1).unwrap()], 1, "signed");
                }
                ArrowType::Float64 => {
                    assert_eq!(tag, 3);
                    assert_eq!(r.u16(r.field(ty, 0).unwrap()), 2, "DOUBLE");
                }
                ArrowType::Utf8 => assert_eq!(tag, 5),
            }
            match want.unit {
                None => assert!(r.field(*f, 6).is_none()),
                Some(u) => {
                    let kv = r.vector(r.field(*f, 6).unwrap());
                    assert_eq!(kv.len(), 1);
                    assert_eq!(r.string(r.field(kv[0], 0).unwrap()), "unit");
                    assert_eq!(r.string(r.field(kv[0], 1).unwrap()), u);
                }
            }
        }
    }
}
