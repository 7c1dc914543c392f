//! The parser of quantities and unit expressions (the grammar is in the module docs of
//! [`crate::units`]).

use super::dimension::MAX_EXPONENT;
use super::table::{apply_decade, lookup, Scale, TEMPERATURE_OFFSETS};
use super::{Dimension, Quantity, UnitError, MAX_DEPTH};

fn is_name_char(c: char) -> bool {
    c.is_alphabetic() || matches!(c, '°' | '℃' | '℉')
}

fn superscript_digit(c: char) -> Option<u32> {
    match c {
        '⁰' => Some(0),
        '¹' => Some(1),
        '²' => Some(2),
        '³' => Some(3),
        '⁴' => Some(4),
        '⁵' => Some(5),
        '⁶' => Some(6),
        '⁷' => Some(7),
        '⁸' => Some(8),
        '⁹' => Some(9),
        _ => None,
    }
}

fn is_superscript_start(c: char) -> bool {
    matches!(c, '⁻' | '⁺') || superscript_digit(c).is_some()
}

fn finish_exponent(magnitude: Option<u64>, negative: bool, start: usize) -> Result<i32, UnitError> {
    match magnitude.and_then(|m| i32::try_from(m).ok()) {
        Some(m) if m <= MAX_EXPONENT => Ok(if negative { -m } else { m }),
        _ => Err(UnitError::ExponentOutOfRange { offset: start }),
    }
}

pub(super) struct Parser<'a> {
    s: &'a str,
    pos: usize,
    depth: usize,
}

impl<'a> Parser<'a> {
    pub(super) fn new(s: &'a str, pos: usize) -> Self {
        Parser { s, pos, depth: 0 }
    }

    fn rest(&self) -> &'a str {
        &self.s[self.pos..]
    }

    fn peek(&self) -> Option<char> {
        self.rest().chars().next()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.pos += c.len_utf8();
        Some(c)
    }

    fn skip_ws(&mut self) {
        while let Some(c) = self.peek() {
            if c.is_whitespace() {
                self.pos += c.len_utf8();
            } else {
                break;
            }
        }
    }

    /// Consumes characters while `f` holds; returns the consumed slice.
    fn take_while(&mut self, f: impl Fn(char) -> bool) -> &'a str {
        let start = self.pos;
        while let Some(c) = self.peek() {
            if f(c) {
                self.pos += c.len_utf8();
            } else {
                break;
            }
        }
        &self.s[start..self.pos]
    }

    /// unit-expr := term (op? term)*
    fn expr(&mut self) -> Result<Scale, UnitError> {
        let mut acc = self.term()?;
        loop {
            self.skip_ws();
            let op_pos = self.pos;
            let divide = match self.peek() {
                None | Some(')') => return Ok(acc),
                Some('*' | '·' | '⋅') => {
                    self.bump();
                    false
                }
                Some('/') => {
                    self.bump();
                    true
                }
                Some(c) if is_name_char(c) || c == '(' || c.is_ascii_digit() => false,
                Some(ch) => return Err(UnitError::UnexpectedChar { ch, offset: op_pos }),
            };
            let rhs = self.term()?;
            let dim = if divide {
                acc.dim.checked_div(rhs.dim)
            } else {
                acc.dim.checked_mul(rhs.dim)
            };
            let decade = if divide {
                acc.decade.checked_sub(rhs.decade)
            } else {
                acc.decade.checked_add(rhs.decade)
            };
            let (Some(dim), Some(decade)) = (dim, decade) else {
                return Err(UnitError::ExponentOutOfRange { offset: op_pos });
            };
            let factor = if divide {
                acc.factor / rhs.factor
            } else {
                acc.factor * rhs.factor
            };
            acc = Scale {
                factor,
                decade,
                dim,
            };
        }
    }

    /// term := factor (('^' int) | superscript-int)?
    fn term(&mut self) -> Result<Scale, UnitError> {
        let base = self.factor()?;
        self.skip_ws();
        let exp_pos = self.pos;
        let n = match self.peek() {
            Some('^') => {
                self.bump();
                self.caret_exponent()?
            }
            Some(c) if is_superscript_start(c) => self.superscript_exponent()?,
            _ => return Ok(base),
        };
        let (Some(dim), Some(decade)) = (base.dim.checked_powi(n), base.decade.checked_mul(n))
        else {
            return Err(UnitError::ExponentOutOfRange { offset: exp_pos });
        };
        Ok(Scale {
            factor: base.factor.powi(n),
            decade,
            dim,
        })
    }

    /// Signed integer after `^`, optionally in parentheses.
    fn caret_exponent(&mut self) -> Result<i32, UnitError> {
        self.skip_ws();
        if self.peek() == Some('(') {
            let open = self.pos;
            self.bump();
            self.skip_ws();
            let n = self.signed_int()?;
            self.skip_ws();
            if self.peek() != Some(')') {
                return Err(UnitError::UnbalancedParen { offset: open });
            }
            self.bump();
            Ok(n)
        } else {
            self.signed_int()
        }
    }

    fn signed_int(&mut self) -> Result<i32, UnitError> {
        let start = self.pos;
        let negative = match self.peek() {
            Some('-' | '−') => {
                self.bump();
                true
            }
            Some('+') => {
                self.bump();
                false
            }
            _ => false,
        };
        let digits = self.take_while(|c| c.is_ascii_digit());
        if digits.is_empty() || matches!(self.peek(), Some('.' | ',')) {
            return Err(UnitError::BadExponent { offset: start });
        }
        finish_exponent(digits.parse::<u64>().ok(), negative, start)
    }

    fn superscript_exponent(&mut self) -> Result<i32, UnitError> {
        let start = self.pos;
        let negative = match self.peek() {
            Some('⁻') => {
                self.bump();
                true
            }
            Some('⁺') => {
                self.bump();
                false
            }
            _ => false,
        };
        let mut value: Option<u64> = Some(0);
        let mut any = false;
        while let Some(d) = self.peek().and_then(superscript_digit) {
            self.bump();
            any = true;
            value = value
                .and_then(|v| v.checked_mul(10))
                .and_then(|v| v.checked_add(u64::from(d)));
        }
        if !any {
            return Err(UnitError::BadExponent { offset: start });
        }
        finish_exponent(value, negative, start)
    }

    /// factor := unit | '1' | '(' unit-expr ')'
    fn factor(&mut self) -> Result<Scale, UnitError> {
        self.skip_ws();
        let start = self.pos;
        match self.peek() {
            None | Some('*' | '·' | '⋅' | '/' | '^') => {
                Err(UnitError::ExpectedUnit { offset: start })
            }
            Some(')') => {
                if self.depth == 0 {
                    Err(UnitError::UnbalancedParen { offset: start })
                } else {
                    Err(UnitError::ExpectedUnit { offset: start })
                }
            }
            Some('(') => {
                if self.depth >= MAX_DEPTH {
                    return Err(UnitError::TooDeep { offset: start });
                }
                self.bump();
                self.depth += 1;
                let inner = self.expr()?;
                self.skip_ws();
                if self.peek() != Some(')') {
                    return Err(UnitError::UnbalancedParen { offset: start });
                }
                self.bump();
                self.depth -= 1;
                Ok(inner)
            }
            Some(c) if c.is_ascii_digit() => {
                let num = self.take_while(|c| c.is_ascii_digit() || c == '.');
                if num == "1" {
                    Ok(Scale::ONE)
                } else {
                    Err(UnitError::NumberInUnit { offset: start })
                }
            }
            Some(c) if is_name_char(c) => {
                let name = self.take_while(is_name_char);
                if TEMPERATURE_OFFSETS.contains(&name) {
                    return Err(UnitError::TemperatureOffset {
                        unit: name.to_string(),
                        offset: start,
                    });
                }
                lookup(name).ok_or_else(|| UnitError::UnknownUnit {
                    unit: name.to_string(),
                    offset: start,
                })
            }
            Some(ch) => Err(UnitError::UnexpectedChar { ch, offset: start }),
        }
    }

    /// Parses a whole unit expression up to the end of the input.
    pub(super) fn full_unit(&mut self) -> Result<Scale, UnitError> {
        let scale = self.expr()?;
        self.skip_ws();
        match self.peek() {
            None => Ok(scale),
            Some(')') => Err(UnitError::UnbalancedParen { offset: self.pos }),
            Some(ch) => Err(UnitError::UnexpectedChar {
                ch,
                offset: self.pos,
            }),
        }
    }

    /// number := [+-]? (digits | digits '.' digits? | '.' digits) ([eE] [+-]? digits)?
    pub(super) fn number(&mut self) -> Result<f64, UnitError> {
        self.skip_ws();
        let start = self.pos;
        let bytes = self.s.as_bytes();
        let mut i = self.pos;
        if i < bytes.len() && matches!(bytes[i], b'+' | b'-') {
            i += 1;
        }
        // Reject the words Rust's float parser would accept.
        let word_end = i + bytes[i..]
            .iter()
            .take_while(|b| b.is_ascii_alphabetic())
            .count();
        let word = &self.s[i..word_end];
        if ["nan", "inf", "infinity"]
            .iter()
            .any(|w| word.eq_ignore_ascii_case(w))
        {
            return Err(UnitError::NotFinite { offset: start });
        }
        let count_digits = |from: usize| {
            bytes[from..]
                .iter()
                .take_while(|b| b.is_ascii_digit())
                .count()
        };
        let int_digits = count_digits(i);
        i += int_digits;
        let mut frac_digits = 0;
        if i < bytes.len() && bytes[i] == b'.' {
            frac_digits = count_digits(i + 1);
            if int_digits > 0 || frac_digits > 0 {
                i += 1 + frac_digits;
            }
        }
        if int_digits == 0 && frac_digits == 0 {
            return Err(UnitError::ExpectedNumber { offset: start });
        }
        if i < bytes.len() && matches!(bytes[i], b'e' | b'E') {
            let mut j = i + 1;
            if j < bytes.len() && matches!(bytes[j], b'+' | b'-') {
                j += 1;
            }
            let exp_digits = count_digits(j);
            if exp_digits > 0 {
                i = j + exp_digits;
            }
        }
        let text = &self.s[start..i];
        let value: f64 = text
            .parse()
            .map_err(|_| UnitError::ExpectedNumber { offset: start })?;
        if !value.is_finite() {
            return Err(UnitError::NotFinite { offset: start });
        }
        self.pos = i;
        Ok(value)
    }
}

/// Parsed quantity plus the byte range of its unit expression.
pub(super) fn parse_quantity_spanned(s: &str) -> Result<(Quantity, usize, usize), UnitError> {
    let mut p = Parser::new(s, 0);
    let value = p.number()?;
    let number_start = s.len() - s.trim_start().len();
    let number_end = p.pos;
    p.skip_ws();
    if p.peek().is_none() {
        return Ok((
            Quantity {
                value,
                dim: Dimension::NONE,
            },
            number_end,
            number_end,
        ));
    }
    let unit_start = p.pos;
    let scale = p.full_unit()?;
    let unit_end = s.trim_end().len();
    let si = apply_decade(value * scale.factor, scale.decade);
    if !si.is_finite() {
        return Err(UnitError::NotFinite {
            offset: number_start,
        });
    }
    Ok((
        Quantity {
            value: si,
            dim: scale.dim,
        },
        unit_start,
        unit_end,
    ))
}
