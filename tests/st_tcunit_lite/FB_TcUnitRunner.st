(* Calls every registered suite each cycle until all their tests are finished, then
   writes TcUnit's report lines. *)
FUNCTION_BLOCK FB_TcUnitRunner
VAR
    AllTestSuitesFinished : BOOL;
END_VAR
END_FUNCTION_BLOCK

METHOD RunTestSuiteTests
VAR
    i : UINT;
    Done : BOOL;
    Tests : INT;
    FailedTests : INT;
END_VAR
IF AllTestSuitesFinished THEN
    RETURN;
END_IF
Done := TRUE;
FOR i := 1 TO GVL_TcUnit.NumberOfInitializedTestSuites DO
    GVL_TcUnit.CurrentTestSuiteBeingCalled := GVL_TcUnit.TestSuiteAddresses[i];
    GVL_TcUnit.TestSuiteAddresses[i]^();
    Done := Done AND GVL_TcUnit.TestSuiteAddresses[i]^.AreAllTestsFinished();
END_FOR
IF NOT Done THEN
    RETURN;
END_IF
AllTestSuitesFinished := TRUE;
FOR i := 1 TO GVL_TcUnit.NumberOfInitializedTestSuites DO
    GVL_TcUnit.TestSuiteAddresses[i]^.Report(Identity := i - 1);
    Tests := Tests + GVL_TcUnit.TestSuiteAddresses[i]^.GetNumberOfTests();
    FailedTests := FailedTests + GVL_TcUnit.TestSuiteAddresses[i]^.GetNumberOfFailedTests();
END_FOR
ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_ERROR, msgFmtStr := '%s',
          strArg := '| ==========TESTS FINISHED RUNNING==========');
ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_ERROR, msgFmtStr := '| Test suites: %s',
          strArg := UINT_TO_STRING(GVL_TcUnit.NumberOfInitializedTestSuites));
ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_ERROR, msgFmtStr := '| Tests: %s',
          strArg := INT_TO_STRING(Tests));
ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_ERROR, msgFmtStr := '| Successful tests: %s',
          strArg := INT_TO_STRING(Tests - FailedTests));
ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_ERROR, msgFmtStr := '| Failed tests: %s',
          strArg := INT_TO_STRING(FailedTests));
ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_ERROR, msgFmtStr := '| Duration: %s',
          strArg := '0');
ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_ERROR, msgFmtStr := '%s',
          strArg := '| ======================================');
END_METHOD

FUNCTION RUN
GVL_TcUnit.TcUnitRunner.RunTestSuiteTests();
END_FUNCTION

FUNCTION TEST
VAR_INPUT
    TestName : STRING(80);
END_VAR
GVL_TcUnit.CurrentTestSuiteBeingCalled^.AddTest(TestName := TestName);
END_FUNCTION

FUNCTION TEST_FINISHED : BOOL
GVL_TcUnit.CurrentTestSuiteBeingCalled^.FinishTest();
TEST_FINISHED := TRUE;
END_FUNCTION
