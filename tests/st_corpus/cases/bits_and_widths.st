(* Bit and partial access, integer widths: re-typed in reduced form from RuSTy's
   tests/correctness/bitaccess.rs and datatypes.rs. *)

(*@ case partial_access_writes  from: rusty bitaccess.rs bitaccess_assignment *)
(*@ expect main.a = 2 *)
(*@ expect main.b = 512 *)
(*@ expect main.c = 33554432 *)
(*@ expect main.d = 144115188075855872 *)
PROGRAM main
VAR a : BYTE := 2#0000_0101; b : WORD; c : DWORD; d : LWORD; END_VAR
a.%X0 := FALSE;
a.1 := TRUE;
a.%X2 := FALSE;
b.%B1 := a;
c.%W1 := b;
d.%D1 := c;
END_PROGRAM

(*@ case variable_bit_index  from: rusty bitaccess.rs bitaccess_with_var_test *)
(*@ na a variable as the bit number (v.%Xn) is RuSTy's; IEC and TwinCAT take a literal *)

(*@ case chained_partial_writes  from: rusty bitaccess.rs bitaccess_chained_assignment *)
(*@ expect main = 144115188075855872 *)
FUNCTION main : LWORD
VAR d : LWORD := 2#0000_0101_0000_0000_0000_0000_0000_0000_0000_0000_0000_0000_0000_0000_0000_0000; END_VAR
d.%D1.%W1.%B1.%X0 := FALSE;
d.%D1.%W1.%B1.1 := TRUE;
d.%D1.%W1.%B1.%X2 := FALSE;
main := d;
END_FUNCTION

(*@ case struct_field_bits  from: rusty bitaccess.rs qualified_reference_assignment *)
(*@ expect main = 2 *)
TYPE myStruct : STRUCT x : BYTE := 1; END_STRUCT END_TYPE
FUNCTION main : BYTE
VAR s : myStruct; END_VAR
s.x := 1;
s.x.%X0 := FALSE;
s.x.%X1 := TRUE;
main := s.x;
END_FUNCTION

(*@ case partial_access_reads  from: rusty bitaccess.rs bitaccess_test *)
(*@ expect main.bit = TRUE *)
(*@ expect main.bt = 171 *)
(*@ expect main.wo = 43981 *)
(*@ expect main.dw = 2882400018 *)
(*@ expect main.bit2 = TRUE *)
PROGRAM main
VAR v : LWORD; bit, bit2 : BOOL; bt : BYTE; wo : WORD; dw : DWORD; END_VAR
v := 16#AB_CD_EF_12_34_56_78_90;
bit := v.%X63;
bt := v.%B7;
wo := v.%W3;
dw := v.%D1;
bit2 := v.%D1.%W1.%B1.%X1;
END_PROGRAM

(*@ case bit_writes_keep_the_other_bits  from: rusty bitaccess.rs bitaccess_assignment_should_not_override_current_values *)
(*@ expect main = 7 *)
FUNCTION main : DINT
VAR_TEMP a : BYTE := 0; c : BOOL := TRUE; END_VAR
a.%X1 := c;
a.%X0 := c;
a.%X2 := c;
main := a;
END_FUNCTION

(*@ case byte_writes_keep_the_other_bytes  from: rusty bitaccess.rs byteaccess_assignment_should_not_override_current_values *)
(*@ expect main = 12823125 *)
FUNCTION main : DINT
VAR_TEMP a : DINT := 0; END_VAR
a.%B1 := 2#1010_1010;
a.%B0 := 2#0101_0101;
a.%B2 := 2#1100_0011;
main := a;
END_FUNCTION

(*@ case literal_sums_narrowed_on_store  from: rusty datatypes.rs same_type_addition *)
(*@ expect main.by1 = 2 *)
(*@ expect main.by3 = 254 *)
(*@ expect main.w2 = 65526 *)
(*@ expect main.w3 = 10 *)
(*@ expect main.i3 = -32759 *)
(*@ expect main.d1 = 65545 *)
(*@ expect main.di3 = -2147483639 *)
(*@ expect main.ul1 = 65545 *)
PROGRAM main
VAR by1, by3 : BYTE; w2, w3 : WORD; i3 : INT; d1 : DWORD; di3 : DINT; ul1 : ULINT; END_VAR
by1 := 1 + 1;
by3 := 255 + 255;
w2 := 65536 - 10;
w3 := 65536 + 10;
i3 := 32767 + 10;
d1 := 65535 + 10;
di3 := 2147483647 + 10;
ul1 := 65535 + 10;
END_PROGRAM

(*@ case integer_stored_in_bool  from: rusty datatypes.rs same_type_addition (bool_1 := 0 + 0) *)
(*@ na RuSTy stores an integer in a BOOL; TwinCAT refuses the implicit conversion (type mismatch), as ours does *)

(*@ case unsigned_byte_widened  from: rusty datatypes.rs unsinged_byte_expansion *)
(*@ expect main.i = 265 *)
PROGRAM main
VAR b : BYTE; i : INT; END_VAR
b := 255;
i := b + 10;
END_PROGRAM

(*@ case byte_plus_sint_in_word  from: rusty datatypes.rs unsinged_byte_expansion2 *)
(*@ expect main.w1 = 245 *)
(*@ expect main.u3 = 245 *)
(*@ expect main.w2 = 500 *)
PROGRAM main
VAR b : BYTE; s : SINT; u3 : USINT; w1, w2 : WORD; END_VAR
b := 255;
s := -10;
u3 := 65525;
w1 := b + s;
w2 := b + u3;
END_PROGRAM

(*@ case uint_udint_sums  from: rusty datatypes.rs unsinged_byte_expansion3 *)
(*@ expect main.r = 141090 *)
PROGRAM main
VAR a1 : UINT := 10000; a2 : UINT := 65535; a3 : UDINT := 10; r : UDINT; END_VAR
r := a1 + (a2 + a3) + (a2 + a3);
END_PROGRAM
