(* A TcUnit test suite: the same text runs on TwinCAT with TcUnit. *)
FUNCTION_BLOCK FB_Counter_Test EXTENDS TcUnit.FB_TestSuite
VAR
    Counter : FB_Counter;
END_VAR
CountsRisingEdges();
StopsAtLimit();
ClampsToRange();
END_FUNCTION_BLOCK

METHOD CountsRisingEdges
VAR_INST
    Cycle : INT;
END_VAR
TEST('CountsRisingEdges');
// one pulse every other cycle, for 6 cycles: 3 edges
Counter(Pulse := (Cycle MOD 2) = 0, Reset := FALSE);
Cycle := Cycle + 1;
IF Cycle = 6 THEN
    AssertEquals_INT(Expected := 3, Actual := Counter.Count, Message := 'three edges');
    AssertFalse(Condition := Counter.Full, Message := 'not full');
    TEST_FINISHED();
END_IF
END_METHOD

METHOD StopsAtLimit
VAR
    Small : FB_Counter;
    i : INT;
END_VAR
TEST('StopsAtLimit');
Small(Reset := TRUE, Limit := 2);
FOR i := 1 TO 5 DO
    Small(Pulse := TRUE, Reset := FALSE);
    Small(Pulse := FALSE);
END_FOR
AssertEquals_INT(Expected := 2, Actual := Small.Count, Message := 'stops at the limit');
AssertTrue(Condition := Small.Full, Message := 'full');
TEST_FINISHED();
END_METHOD

METHOD ClampsToRange
TEST('ClampsToRange');
AssertEquals_INT(Expected := 5, Actual := F_Clamp(Value := 9, Low := 0, High := 5),
                 Message := 'above');
AssertEquals_INT(Expected := 0, Actual := F_Clamp(Value := -3, Low := 0, High := 5),
                 Message := 'below');
TEST_FINISHED();
END_METHOD

PROGRAM PRG_TEST
VAR
    CounterTest : FB_Counter_Test;
END_VAR
TcUnit.RUN();
END_PROGRAM
