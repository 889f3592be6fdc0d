"""Contains all the data models used in inputs/outputs"""

from .accounting_stats import AccountingStats
from .bench_detail import BenchDetail
from .bench_list import BenchList
from .bench_row import BenchRow
from .bench_status import BenchStatus
from .bench_view import BenchView
from .calibration_request import CalibrationRequest
from .calibration_state import CalibrationState
from .calibration_view import CalibrationView
from .calibration_view_progress import CalibrationViewProgress
from .calibration_view_report import CalibrationViewReport
from .controller import Controller
from .error_body import ErrorBody
from .events_response_200 import EventsResponse200
from .events_response_200_event import EventsResponse200Event
from .fault_kind_type_0 import FaultKindType0
from .fault_kind_type_0_kind import FaultKindType0Kind
from .fault_kind_type_1 import FaultKindType1
from .fault_kind_type_1_kind import FaultKindType1Kind
from .fault_kind_type_2 import FaultKindType2
from .fault_kind_type_2_kind import FaultKindType2Kind
from .fault_kind_type_3 import FaultKindType3
from .fault_kind_type_3_kind import FaultKindType3Kind
from .fault_kind_type_4 import FaultKindType4
from .fault_kind_type_4_kind import FaultKindType4Kind
from .fault_kind_type_5 import FaultKindType5
from .fault_kind_type_5_kind import FaultKindType5Kind
from .fault_kind_type_6 import FaultKindType6
from .fault_kind_type_6_kind import FaultKindType6Kind
from .fault_request import FaultRequest
from .firmware_info import FirmwareInfo
from .get_profile_response_200 import GetProfileResponse200
from .health import Health
from .lease import Lease
from .lease_request import LeaseRequest
from .link_health import LinkHealth
from .link_history_entry import LinkHistoryEntry
from .link_state import LinkState
from .link_totals import LinkTotals
from .live_sample import LiveSample
from .measurement import Measurement
from .measurement_limit import MeasurementLimit
from .on_interrupt import OnInterrupt
from .point_request import PointRequest
from .profile_summary import ProfileSummary
from .progress import Progress
from .pruned_file import PrunedFile
from .recruitment_histogram import RecruitmentHistogram
from .recruitment_segment import RecruitmentSegment
from .release_request import ReleaseRequest
from .retention_view import RetentionView
from .run import Run
from .run_event import RunEvent
from .run_event_kind import RunEventKind
from .run_event_page import RunEventPage
from .run_event_summary import RunEventSummary
from .run_event_summary_by_kind import RunEventSummaryByKind
from .run_metrics import RunMetrics
from .run_metrics_view import RunMetricsView
from .run_page import RunPage
from .run_request import RunRequest
from .run_request_gains import RunRequestGains
from .run_request_limits import RunRequestLimits
from .run_request_profile import RunRequestProfile
from .run_state import RunState
from .sample_row import SampleRow
from .scheduling_type_0 import SchedulingType0
from .scheduling_type_0_policy import SchedulingType0Policy
from .scheduling_type_1 import SchedulingType1
from .scheduling_type_1_policy import SchedulingType1Policy
from .sequence_stats import SequenceStats
from .side_name import SideName
from .stall_criteria import StallCriteria
from .suite_counts import SuiteCounts
from .suite_created import SuiteCreated
from .suite_entry_request import SuiteEntryRequest
from .suite_entry_view import SuiteEntryView
from .suite_request import SuiteRequest
from .suite_run_ref import SuiteRunRef
from .suite_state import SuiteState
from .suite_verdict import SuiteVerdict
from .suite_view import SuiteView
from .trajectory_request_type_0 import TrajectoryRequestType0
from .trajectory_request_type_0_kind import TrajectoryRequestType0Kind
from .trajectory_request_type_1 import TrajectoryRequestType1
from .trajectory_request_type_1_kind import TrajectoryRequestType1Kind
from .trajectory_request_type_2 import TrajectoryRequestType2
from .trajectory_request_type_2_kind import TrajectoryRequestType2Kind
from .trajectory_request_type_3 import TrajectoryRequestType3
from .trajectory_request_type_3_kind import TrajectoryRequestType3Kind
from .trajectory_request_type_4 import TrajectoryRequestType4
from .trajectory_request_type_4_kind import TrajectoryRequestType4Kind
from .twin_state import TwinState
from .twin_view import TwinView
from .verdict import Verdict

__all__ = (
    "AccountingStats",
    "BenchDetail",
    "BenchList",
    "BenchRow",
    "BenchStatus",
    "BenchView",
    "CalibrationRequest",
    "CalibrationState",
    "CalibrationView",
    "CalibrationViewProgress",
    "CalibrationViewReport",
    "Controller",
    "ErrorBody",
    "EventsResponse200",
    "EventsResponse200Event",
    "FaultKindType0",
    "FaultKindType0Kind",
    "FaultKindType1",
    "FaultKindType1Kind",
    "FaultKindType2",
    "FaultKindType2Kind",
    "FaultKindType3",
    "FaultKindType3Kind",
    "FaultKindType4",
    "FaultKindType4Kind",
    "FaultKindType5",
    "FaultKindType5Kind",
    "FaultKindType6",
    "FaultKindType6Kind",
    "FaultRequest",
    "FirmwareInfo",
    "GetProfileResponse200",
    "Health",
    "Lease",
    "LeaseRequest",
    "LinkHealth",
    "LinkHistoryEntry",
    "LinkState",
    "LinkTotals",
    "LiveSample",
    "Measurement",
    "MeasurementLimit",
    "OnInterrupt",
    "PointRequest",
    "ProfileSummary",
    "Progress",
    "PrunedFile",
    "RecruitmentHistogram",
    "RecruitmentSegment",
    "ReleaseRequest",
    "RetentionView",
    "Run",
    "RunEvent",
    "RunEventKind",
    "RunEventPage",
    "RunEventSummary",
    "RunEventSummaryByKind",
    "RunMetrics",
    "RunMetricsView",
    "RunPage",
    "RunRequest",
    "RunRequestGains",
    "RunRequestLimits",
    "RunRequestProfile",
    "RunState",
    "SampleRow",
    "SchedulingType0",
    "SchedulingType0Policy",
    "SchedulingType1",
    "SchedulingType1Policy",
    "SequenceStats",
    "SideName",
    "StallCriteria",
    "SuiteCounts",
    "SuiteCreated",
    "SuiteEntryRequest",
    "SuiteEntryView",
    "SuiteRequest",
    "SuiteRunRef",
    "SuiteState",
    "SuiteVerdict",
    "SuiteView",
    "TrajectoryRequestType0",
    "TrajectoryRequestType0Kind",
    "TrajectoryRequestType1",
    "TrajectoryRequestType1Kind",
    "TrajectoryRequestType2",
    "TrajectoryRequestType2Kind",
    "TrajectoryRequestType3",
    "TrajectoryRequestType3Kind",
    "TrajectoryRequestType4",
    "TrajectoryRequestType4Kind",
    "TwinState",
    "TwinView",
    "Verdict",
)
