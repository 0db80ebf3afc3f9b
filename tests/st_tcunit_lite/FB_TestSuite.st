(* A test suite: a user's block EXTENDS it; its body calls the tests (METHODs), each
   opens with TEST('name'), asserts, and ends with TEST_FINISHED(). *)
FUNCTION_BLOCK FB_TestSuite
VAR
    {attribute 'instance-path'}
    InstancePath : STRING(255);
    NumberOfTests : INT;
    Names : ARRAY[1..100] OF STRING(80);
    Failed : ARRAY[1..100] OF BOOL;
    Finished : ARRAY[1..100] OF BOOL;
    Asserts : ARRAY[1..100] OF UINT;
    Messages : ARRAY[1..100] OF STRING(255);
    Current : INT;
END_VAR
END_FUNCTION_BLOCK

METHOD FB_init : BOOL
VAR_INPUT
    bInitRetains : BOOL;
    bInCopyCode : BOOL;
END_VAR
GVL_TcUnit.NumberOfInitializedTestSuites := GVL_TcUnit.NumberOfInitializedTestSuites + 1;
GVL_TcUnit.TestSuiteAddresses[GVL_TcUnit.NumberOfInitializedTestSuites] := THIS;
END_METHOD

METHOD AddTest
VAR_INPUT
    TestName : STRING(80);
END_VAR
VAR
    i : INT;
END_VAR
FOR i := 1 TO NumberOfTests DO
    IF Names[i] = TestName THEN
        Current := i;
        RETURN;
    END_IF
END_FOR
NumberOfTests := NumberOfTests + 1;
Names[NumberOfTests] := TestName;
Current := NumberOfTests;
END_METHOD

METHOD FinishTest
IF Current > 0 THEN
    Finished[Current] := TRUE;
END_IF
END_METHOD

METHOD AreAllTestsFinished : BOOL
VAR
    i : INT;
END_VAR
AreAllTestsFinished := TRUE;
FOR i := 1 TO NumberOfTests DO
    AreAllTestsFinished := AreAllTestsFinished AND Finished[i];
END_FOR
END_METHOD

METHOD GetNumberOfTests : INT
GetNumberOfTests := NumberOfTests;
END_METHOD

METHOD GetNumberOfFailedTests : INT
VAR
    i : INT;
END_VAR
FOR i := 1 TO NumberOfTests DO
    IF Failed[i] THEN
        GetNumberOfFailedTests := GetNumberOfFailedTests + 1;
    END_IF
END_FOR
END_METHOD

METHOD Check
VAR_INPUT
    Passed : BOOL;
    Expected : STRING(255);
    Actual : STRING(255);
    Message : STRING(255);
END_VAR
IF Current = 0 OR_ELSE Finished[Current] THEN
    RETURN;
END_IF
Asserts[Current] := Asserts[Current] + 1;
IF NOT Passed AND NOT Failed[Current] THEN
    Failed[Current] := TRUE;
    Messages[Current] := Message;
    ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_ERROR,
              msgFmtStr := CONCAT(CONCAT(CONCAT('FAILED TEST $'', InstancePath), '@'),
                                  CONCAT(Names[Current], '$', %s')),
              strArg := CONCAT(CONCAT(CONCAT('EXP: ', Expected), CONCAT(', ACT: ', Actual)),
                               CONCAT(', MSG: ', Message)));
END_IF
END_METHOD

METHOD AssertTrue
VAR_INPUT
    Condition : BOOL;
    Message : STRING(255);
END_VAR
Check(Passed := Condition, Expected := 'TRUE', Actual := BOOL_TO_STRING(Condition),
      Message := Message);
END_METHOD

METHOD AssertFalse
VAR_INPUT
    Condition : BOOL;
    Message : STRING(255);
END_VAR
Check(Passed := NOT Condition, Expected := 'FALSE', Actual := BOOL_TO_STRING(Condition),
      Message := Message);
END_METHOD

METHOD AssertEquals_BOOL
VAR_INPUT
    Expected : BOOL;
    Actual : BOOL;
    Message : STRING(255);
END_VAR
Check(Passed := Expected = Actual, Expected := BOOL_TO_STRING(Expected),
      Actual := BOOL_TO_STRING(Actual), Message := Message);
END_METHOD

METHOD AssertEquals_INT
VAR_INPUT
    Expected : INT;
    Actual : INT;
    Message : STRING(255);
END_VAR
Check(Passed := Expected = Actual, Expected := INT_TO_STRING(Expected),
      Actual := INT_TO_STRING(Actual), Message := Message);
END_METHOD

METHOD AssertEquals_DINT
VAR_INPUT
    Expected : DINT;
    Actual : DINT;
    Message : STRING(255);
END_VAR
Check(Passed := Expected = Actual, Expected := DINT_TO_STRING(Expected),
      Actual := DINT_TO_STRING(Actual), Message := Message);
END_METHOD

METHOD AssertEquals_LREAL
VAR_INPUT
    Expected : LREAL;
    Actual : LREAL;
    Delta : LREAL;
    Message : STRING(255);
END_VAR
Check(Passed := ABS(Expected - Actual) <= Delta, Expected := LREAL_TO_STRING(Expected),
      Actual := LREAL_TO_STRING(Actual), Message := Message);
END_METHOD

METHOD AssertEquals_STRING
VAR_INPUT
    Expected : STRING(255);
    Actual : STRING(255);
    Message : STRING(255);
END_VAR
Check(Passed := Expected = Actual, Expected := Expected, Actual := Actual,
      Message := Message);
END_METHOD

METHOD Report
VAR_INPUT
    Identity : UINT;
END_VAR
VAR
    i : INT;
    Status : STRING(8);
END_VAR
ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_HINT,
          msgFmtStr := CONCAT(CONCAT('| Test suite ID=', UINT_TO_STRING(Identity)), ' $'%s$''),
          strArg := InstancePath);
ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_HINT,
          msgFmtStr := CONCAT(CONCAT(CONCAT('| ID=', UINT_TO_STRING(Identity)),
                                     CONCAT(' number of tests=', INT_TO_STRING(NumberOfTests))),
                              CONCAT(', number of failed tests=',
                                     CONCAT(INT_TO_STRING(GetNumberOfFailedTests()),
                                            ', duration=0'))),
          strArg := '');
FOR i := 1 TO NumberOfTests DO
    ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_HINT, msgFmtStr := '| Test name=%s',
              strArg := Names[i]);
    ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_HINT, msgFmtStr := '| Test class name=%s',
              strArg := InstancePath);
    IF Failed[i] THEN
        Status := 'FAIL';
    ELSE
        Status := 'PASS';
    END_IF
    ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_HINT,
              msgFmtStr := CONCAT(CONCAT('| Test status=', Status),
                                  CONCAT(', number of asserts=',
                                         CONCAT(UINT_TO_STRING(Asserts[i]), ', duration=0'))),
              strArg := '');
    IF LEN(Messages[i]) > 0 THEN
        ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_HINT, msgFmtStr := '| Test assert message=%s',
                  strArg := Messages[i]);
    END_IF
END_FOR
END_METHOD
