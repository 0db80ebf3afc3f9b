(* A block under test: counts rising edges of Pulse up to Limit, Reset clears. *)
FUNCTION_BLOCK FB_Counter
VAR_INPUT
    Pulse : BOOL;
    Reset : BOOL;
    Limit : INT := 10;
END_VAR
VAR_OUTPUT
    Count : INT;
    Full : BOOL;
END_VAR
VAR
    Edge : R_TRIG;
END_VAR
Edge(CLK := Pulse);
IF Reset THEN
    Count := 0;
ELSIF Edge.Q AND Count < Limit THEN
    Count := Count + 1;
END_IF
Full := Count >= Limit;
END_FUNCTION_BLOCK

FUNCTION F_Clamp : INT
VAR_INPUT
    Value : INT;
    Low : INT;
    High : INT;
END_VAR
F_Clamp := MIN(MAX(Value, Low), High);
END_FUNCTION
