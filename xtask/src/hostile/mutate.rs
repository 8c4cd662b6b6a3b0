//! The fixed pseudo-random mutations of logs, and the extreme values put
//! into scenarios.

/// splitmix64: the trials' fixed pseudo-random choices.
pub(super) struct Rng(pub(super) u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1.7e308",
    "1e-320",
    "",
    ",",
    "\n",
    "\r\n",
    "\0",
    "#",
    "99999999999999999999999",
    "é",
    "1,2,3,4,5,6,7,8,9,10,11,12,13,14",
];

/// One to three structured changes to a file's bytes.
pub(super) fn mutate(b: &[u8], rng: &mut Rng) -> (Vec<u8>, String) {
    let mut b = b.to_vec();
    let mut what = Vec::new();
    for _ in 0..=rng.below(3) {
        let len = b.len();
        let at = rng.below(len + 1);
        match rng.below(5) {
            0 => {
                b.truncate(at);
                what.push(format!("cut at {at}"));
            }
            1 if len > 0 => {
                let v = (rng.next() & 0xff) as u8;
                b[at.min(len - 1)] = v;
                what.push(format!("byte {at} = {v}"));
            }
            2 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                b.splice(at..at, t.bytes());
                what.push(format!("insert {t:?} at {at}"));
            }
            3 => {
                let n = rng.below(64);
                let e = (at + n).min(len);
                b.drain(at..e);
                what.push(format!("delete {at}..{e}"));
            }
            _ => {
                // Repeat the line holding `at` (a repeated time stamp).
                let s = b[..at]
                    .iter()
                    .rposition(|c| *c == b'\n')
                    .map_or(0, |i| i + 1);
                let e = b[at..]
                    .iter()
                    .position(|c| *c == b'\n')
                    .map_or(len, |i| at + i + 1);
                let line = b[s..e].to_vec();
                b.splice(e..e, line);
                what.push(format!("repeat the line at {at}"));
            }
        }
    }
    (b, what.join("; "))
}

/// Every leaf of a TOML table: its dotted path (array elements as indices).
pub(super) fn leaves(v: &toml::Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                path.push(k.clone());
                leaves(v, path, out);
                path.pop();
            }
        }
        toml::Value::Array(a) if a.iter().any(|x| x.is_table()) => {
            for (i, v) in a.iter().enumerate() {
                path.push(i.to_string());
                leaves(v, path, out);
                path.pop();
            }
        }
        _ => out.push(path.clone()),
    }
}

pub(super) fn set(v: &mut toml::Value, path: &[String], new: toml::Value) {
    let Some((k, rest)) = path.split_first() else {
        *v = new;
        return;
    };
    let child = match v {
        toml::Value::Table(t) => t.get_mut(k),
        toml::Value::Array(a) => k.parse::<usize>().ok().and_then(|i| a.get_mut(i)),
        _ => None,
    };
    if let Some(c) = child {
        set(c, rest, new);
    }
}

pub(super) fn values() -> Vec<(&'static str, toml::Value)> {
    use toml::Value as V;
    vec![
        ("0", V::Integer(0)),
        ("-1", V::Integer(-1)),
        ("1e-300", V::Float(1e-300)),
        ("1e300", V::Float(1e300)),
        ("nan", V::Float(f64::NAN)),
        ("inf", V::Float(f64::INFINITY)),
        ("-inf", V::Float(f64::NEG_INFINITY)),
        ("1e12", V::Float(1e12)),
        ("i64::MAX", V::Integer(i64::MAX)),
        ("i64::MIN", V::Integer(i64::MIN)),
        ("\"\"", V::String(String::new())),
        ("\"/dev/zero\"", V::String("/dev/zero".into())),
        ("[]", V::Array(vec![])),
        ("[1e300; 3]", V::Array(vec![V::Float(1e300); 3])),
        ("true", V::Boolean(true)),
    ]
}
